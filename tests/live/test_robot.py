"""lira query --robot against the simulated robot: the user study's scenarios 2 to 4 resolved live,
in each feedback mode, by a teacher who only answers at the protocol (label) or only pushes and
moves the arm (push, move)."""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from lira_cli.demo.roles import RoleSpec
from lira_cli.geometry.transforms import FloatArray
from lira_cli.model import Feedback, load_model
from lira_cli.query import QuerySettings, Scene, Session, load_scene
from lira_cli.robots.hands import Hands, ScriptedTeacher, Touch
from lira_cli.robots.robot import FRANKA_TOPIC, SimRobot, stacking_intent
from lira_cli.sim.tasks import BOX, random_stacking
from tests.live.servers import sim_robot
from tests.query.teacher import standing, truth, truthful
from tests.support import SAMPLES, Lira, copy_task

SCENARIOS = ("scenario_2", "scenario_3", "scenario_4")
#: Faster than a person would let a robot move, so that the tests take seconds. The scripted
#: teacher pushes 0.3 s after the arm comes to rest at a wrong goal, and lira feels the push
#: about 0.25 s after it sees the goal reached: a yes taken after 1.5 s untouched leaves a
#: margin of 6x (the one wall-clock window of these tests).
FAST = ("--answer-wait", "1.5", "--move-rest", "0.6")
#: The physical robot's tests judge lira only where the robot kept up with real time (a robot
#: does; a simulator on a busy machine may not).
PACE = 0.9


def file_answers(
    task: Path,
    mode: Feedback,
    scenarios: tuple[str, ...] = SCENARIOS,
    meant: dict[int, list[str]] | None = None,
    rules: bool = False,
) -> list[tuple[int, list[dict[str, Any]]]]:
    """The same queries on the JSON scenes, one after the other: questions and protocol answers.

    On a robot lira asks segment by segment (``rules=False``); a live scene without a robot is
    queried exactly as a file is, rule questions included."""
    model = load_model(task)
    meant = meant or truth("stacking")
    out = []
    for scenario in scenarios:
        scene = load_scene(SAMPLES / "stacking" / "scenes" / f"{scenario}.json", RoleSpec())
        session = Session(model, scene, QuerySettings(feedback=mode, rules=rules))
        session.start()
        answers = []
        while standing(session) is not None:
            given = truthful(session, meant, mode)
            answers.append(
                given.model_dump(exclude_none=True, exclude={"kind"}) | {"answer": given.kind}
            )
            session.answer(given)
        out.append((session.questions, answers))
        model = session.model
    return out


def box_5_elsewhere(
    stacking: Path, mode: Feedback
) -> tuple[FloatArray, ScriptedTeacher, int, list[dict[str, Any]]]:
    """A teacher who means box 5 where the demonstration put it in the robot's own coordinates
    (the base frame's candidate) instead of on box 6: that place, the teacher, and the questions
    and answers of scenario 2 on files for that meaning."""
    model = load_model(stacking)
    spot = next(
        np.array(c.relative_goal.position)
        for c in model.segments[5].candidates
        if c.frames == [model.base_frame]
    )
    hands: Hands = {"push": "push", "move": "move"}.get(mode, "none")  # type: ignore[assignment]
    teacher = ScriptedTeacher(stacking_intent(), hands, spots={"box_5": spot})
    meant = {**truth("stacking"), 6: [model.base_frame]}
    [(questions, answers)] = file_answers(stacking, mode, ("scenario_2",), meant)
    return spot, teacher, questions, answers


def events(stdout: str) -> list[dict[str, Any]]:
    """The protocol's events."""
    return [json.loads(line) for line in stdout.splitlines() if line.strip()]


def assert_answered_after_let_go(robot: SimRobot, teacher: ScriptedTeacher, pushes: int) -> None:
    """Each push was answered once, after the hand let go: no goal reached the robot while the
    teacher's hand was on the arm."""
    assert len(teacher.pushes) == pushes
    for start, end in teacher.pushes:
        assert not [t for t in robot.arm.goal_times if start <= t <= end], (start, end)


def assert_stacked(robot: SimRobot, intent: dict[str, str] | None = None) -> None:
    """Every object ends within 1 cm of where the teacher meant: on top of its target."""
    for top, bottom in (intent or stacking_intent()).items():
        meant = robot.objects[bottom][:3, 3] + [0.0, 0.0, BOX]
        assert np.linalg.norm(robot.objects[top][:3, 3] - meant) < 0.01, (top, bottom)


def run_live(
    lira: Lira, task: Path, robot: SimRobot, mode: Feedback, stdin: str = "", *extra: str
) -> Any:
    return lira(
        "query", task, "--scene", robot.address, "--robot", robot.address, "--execute",
        "--feedback", mode, "--protocol", "jsonl", *FAST, *extra, stdin=stdin,
    )  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["label", "push", "move"])
def test_the_user_study_resolved_live_asks_as_often_as_on_files(
    lira: Lira, stacking: Path, tmp_path: Path, mode: Feedback, monkeypatch: pytest.MonkeyPatch
) -> None:
    task = copy_task(stacking, tmp_path)
    expected = file_answers(stacking, mode)
    for scenario, (questions, answers) in zip(SCENARIOS, expected, strict=True):
        hands = "none" if mode == "label" else mode
        teacher = ScriptedTeacher(stacking_intent(), hands)
        with sim_robot(scenario, teacher=teacher, speed=0.6) as robot:
            stdin = "".join(json.dumps(a) + "\n" for a in answers) if mode == "label" else ""
            result = run_live(lira, task, robot, mode, stdin)
            assert result.exit_code == 0, (scenario, result.stdout[-3000:], result.stderr)
            said = events(result.stdout)
            written = (
                str(task) if questions else None
            )  # a query that changes nothing writes nothing
            assert said[-1] == {"event": "done", "questions": questions, "written": written}
            kinds = [e["event"] for e in said]
            assert kinds.count("action") == 6
            assert kinds.count("gripper") == 6
            felt = {"push": "push", "move": "moved"}.get(mode)
            if felt:  # every correction was felt in the arm, none was typed
                assert kinds.count(felt) == sum(a["answer"] == mode for a in answers)
            assert_stacked(robot)
            # Each answer of this scene is recorded with the goal the robot was sent for it.
            sent = [(e["segment"], e["goal"]) for e in said if e["event"] == "goal_sent"]
            for entry in load_model(task).history[-questions:] if questions else []:
                assert entry.sent is not None
                assert (entry.segment, entry.sent.model_dump(mode="json")) in sent
    history = load_model(task).history
    assert len(history) == sum(q for q, _ in expected)
    monkeypatch.setenv("COLUMNS", "400")  # one line a row
    shown = lira("history", task)
    assert shown.stdout.count("(on the robot, at ") == len(history), shown.stdout


@pytest.mark.slow
@pytest.mark.parametrize(
    ("mode", "signal"), [("push", "displacement"), ("push", "force"), ("move", None)]
)
def test_a_teacher_who_means_another_place_corrects_the_arm_and_lira_follows(
    lira: Lira, stacking: Path, tmp_path: Path, mode: Feedback, signal: str | None
) -> None:
    # Box 5 goes where the demonstration put it in the robot's own coordinates (the base
    # frame's candidate), not on box 6 as the priors propose first.
    spot, teacher, questions, answers = box_5_elsewhere(stacking, mode)
    corrections = sum(a["answer"] == mode for a in answers)
    assert corrections >= 1
    task = copy_task(stacking, tmp_path)
    # With a FrankaState end-effector, the arm's force estimate is the push (noisy, as is mocap).
    force = signal == "force"
    # A carried box weighs 8 N in the force estimate (an unmodelled load), which is biased as a
    # force sensor is: no push either.
    noisy = (
        {"franka": True, "force_noise": 1.0, "jitter": 0.001, "load_weight": 8.0,
         "force_bias": (1.5, -2.0, 3.0)}
        if force else {}
    )  # fmt: skip
    extra = ("--ee", FRANKA_TOPIC) if force else ()
    with sim_robot("scenario_2", teacher=teacher, speed=0.6, **noisy) as robot:
        result = run_live(lira, task, robot, mode, "", *extra)
        assert result.exit_code == 0, (result.stdout[-3000:], result.stderr)
        said = events(result.stdout)
        assert said[-1] == {"event": "done", "questions": questions, "written": str(task)}
        felt = [e for e in said if e["event"] == ("push" if mode == "push" else "moved")]
        assert len(felt) == corrections
        if signal:
            assert {e["signal"] for e in felt} == {signal}
            assert_answered_after_let_go(robot, teacher, corrections)
        assert_stacked(robot, {k: v for k, v in stacking_intent().items() if k != "box_5"})
        # Grasped 2 cm below its top: the box's frame stands 2 cm above the end-effector.
        assert (
            np.linalg.norm(robot.objects["box_5"][:3, 3] - (spot + np.array([0.0, 0.0, 0.02])))
            < 0.01
        )
    kinds = [h.answer.kind for h in load_model(task).history]
    assert kinds == [a["answer"] for a in answers]


@pytest.mark.slow
@pytest.mark.parametrize(
    ("mode", "lean"),
    [("label", None), ("push", None), ("move", None), ("move", 4.0)],
    ids=["label", "push", "move", "move-leaning-4N"],
)
def test_on_the_physical_panda_the_teachers_force_corrects_the_arm_and_lira_follows(
    kinesthetic: Path, tmp_path: Path, mode: Feedback, lean: float | None
) -> None:
    pytest.importorskip("mujoco", reason="the physical robot needs mujoco (lira-cli[sim])")
    # The arm a spring under franka_ros's impedance law, the hand a force (a push of 10 N, felt
    # in the noisy force estimate; a move dragging the arm, which lira makes compliant), boxes
    # held by friction; box 5 goes where the demonstration put it. Goals are approached from
    # 10 cm above: straight on, the open fingers sweep box 1 off its place.
    # The task is learned from a kinesthetic demonstration on the same physical arm.
    spot, teacher, questions, answers = box_5_elsewhere(kinesthetic, mode)
    # The demonstration's own hand set boxes down up to 6 mm off centre: the teacher judges
    # which box the arm is over (2 cm), as a person does.
    teacher.right = 0.02
    # A hand leaning 4 N (moving on only as the arm gives) and, where the arm does not give
    # (box 5 pressed on box 6 takes its first newtons), 4 N/s harder, as a person leans.
    teacher.lean, teacher.harder = lean, 4.0
    # What the hand does, shown with a failure (pytest's captured stderr).
    teacher.say = lambda text: print(text, file=sys.stderr)
    task = copy_task(kinesthetic, tmp_path)
    options = {"franka": True, "force_noise": 1.0, "force_bias": (1.5, -2.0, 3.0), "physics": True}
    with sim_robot("scenario_2", teacher=teacher, **options) as robot:
        # lira in a process of its own, as beside a robot: the physics' 1 kHz loop in this one
        # must not wait for lira's turn at the interpreter lock
        extra = ("--ee", FRANKA_TOPIC, "--approach", "0.1", "--compliance", "stiffness")
        # Label: the teacher answers at the protocol, as on files (no, then yes).
        typed = "".join(json.dumps(a) + "\n" for a in answers) if mode == "label" else ""
        result = subprocess.run(
            [sys.executable, "-m", "lira_cli", "query", str(task), "--scene", robot.address,
             "--robot", robot.address, "--execute", "--feedback", mode, "--protocol", "jsonl",
             *FAST, *extra],
            capture_output=True, text=True, input=typed, check=False, timeout=600,
        )  # fmt: skip
        said = events(result.stdout)
        robot_said = [
            {k: v for k, v in e.items() if k in ("event", "segment", "direction", "position")}
            for e in said
            if e["event"] in ("push", "moved", "resolved", "goal_reached", "error")
        ]
        if robot.slowest < PACE:
            pytest.skip(
                f"the physical robot fell behind real time ({robot.slowest:.2f}x: this machine "
                "is busy), and lira's timing is the wall clock's: `python benchmarks/"
                "bench_physics.py` says how fast it runs here"
            )
        felt = [e for e in said if e["event"] == ("push" if mode == "push" else "moved")]
        assert result.returncode == 0, (felt, result.stderr, robot.slowest, robot_said)
        assert said[-1] == {"event": "done", "questions": questions, "written": str(task)}
        contacts = robot.physical.contacts()  # the hand's force above 1 N
        if mode == "label":
            assert felt == []
            assert contacts == []  # nobody touched the arm
            assert sum(a["answer"] == "no" for a in answers) >= 1
        else:
            assert len(felt) == sum(a["answer"] == mode for a in answers) >= 1
        if mode == "push":
            assert {e["signal"] for e in felt} == {"force"}
            assert_answered_after_let_go(robot, teacher, len(felt))
            # The paper: about a second of contact a correction.
            assert len(contacts) == len(felt)
            assert all(end - start <= 1.5 for start, end, _ in contacts), contacts
        elif mode == "move":
            # lira made the arm compliant (comply, then stiff before the next goal).
            actions = [e["action"] for e in said if e["event"] == "action"]
            assert actions.count("comply") == actions.count("stiff") == len(felt), [
                e
                for e in said
                if e["event"] in ("action", "moved", "goal_sent", "goal_reached", "ask")
            ]
        assert_stacked(robot, {k: v for k, v in stacking_intent().items() if k != "box_5"})
        # Released where the demonstration put it (on box 6 then, 5 cm up), it falls to the
        # table below: there, within 1 cm, upright on the table.
        placed = robot.objects["box_5"]
        assert np.linalg.norm(placed[:2, 3] - spot[:2]) < 0.01
        assert placed[2, 3] == pytest.approx(BOX, abs=0.003)
        assert placed[2, 2] > 0.99
    kinds = [h.answer.kind for h in load_model(task).history]
    assert kinds == [a["answer"] for a in answers]


@pytest.mark.slow
def test_on_the_physical_panda_a_random_scene_is_stacked_as_the_teacher_means(
    kinesthetic: Path, tmp_path: Path
) -> None:
    # The bench's first random scene (benchmarks/bench_teaching.py --random): six boxes
    # anywhere on the table, turned, on a task learned only from the kinesthetic
    # demonstration: the physics grasps and stacks each box where the teacher means, asking
    # as often as on files.
    layout = random_stacking(np.random.default_rng(27))
    model = load_model(kinesthetic)
    scene = Scene("random", model.base_frame, {model.base_frame: np.eye(4), **layout})
    session = Session(model, scene, QuerySettings(feedback="push", rules=False))
    session.start()
    while standing(session) is not None:
        session.answer(truthful(session, truth("stacking"), "push"))
    teacher = ScriptedTeacher(stacking_intent(), "push", right=0.02)
    task = copy_task(kinesthetic, tmp_path)
    robot = SimRobot(
        layout, teacher=teacher, franka=True, force_noise=1.0, force_bias=(1.5, -2.0, 3.0),
        physics=True,
    )  # fmt: skip
    try:
        extra = ("--ee", FRANKA_TOPIC, "--approach", "0.1", "--reach-tolerance", "0.01")
        result = subprocess.run(
            [sys.executable, "-m", "lira_cli", "query", str(task), "--scene", robot.address,
             "--robot", robot.address, "--execute", "--feedback", "push", "--protocol", "jsonl",
             *FAST, *extra],
            capture_output=True, text=True, stdin=subprocess.DEVNULL, check=False, timeout=600,
        )  # fmt: skip
    finally:
        robot.stop()
    if robot.slowest < PACE:
        pytest.skip(f"the physical robot fell behind real time ({robot.slowest:.2f}x)")
    assert result.returncode == 0, result.stderr
    said = events(result.stdout)
    assert said[-1]["questions"] == session.questions
    assert [e["event"] for e in said].count("gripper") == 6
    assert_stacked(robot)
    assert all(robot.objects[top][2, 2] > 0.99 for top in stacking_intent())  # upright


@dataclass
class Knocks:
    """No teacher, but something that swings the arm 3 cm off its way for 60 ms each time it
    starts towards a goal: as franka_ros's controller does for an instant when a 10 cm
    approach is taken at speed (or a cable snags)."""

    dt: float = 0.01
    #: When it swung the arm.
    times: list[float] = field(default_factory=list)
    _goal: FloatArray | None = None
    _since: float = 0.0

    def meant(self, carried: str, objects: Any, ee_in_object: FloatArray) -> FloatArray | None:
        return None

    def touch(
        self, t: float, goal: FloatArray | None, ee: FloatArray, at_rest: bool, meant: Any
    ) -> Touch:
        if goal is None or at_rest:
            return Touch()
        if self._goal is None or np.linalg.norm(goal - self._goal) > 1e-6:
            self._goal, self._since = goal.copy(), t + 0.1
            self.times.append(self._since)
        if self._since <= t < self._since + 0.06:
            return Touch(offset=np.array([0.0, 0.03, 0.0]))
        return Touch()


@pytest.mark.slow
def test_in_move_mode_an_arm_swung_off_its_way_for_an_instant_is_not_a_teachers_move(
    lira: Lira, stacking: Path, tmp_path: Path
) -> None:
    # The teacher means what the priors propose: every goal a yes, the arm never made
    # compliant. Made compliant by the swing, the arm would rest where it was swung to, and
    # that rest would be taken for a move: a goal the teacher never meant.
    assert_no_move(lira, copy_task(stacking, tmp_path), Knocks())


@dataclass
class Wobbles:
    """No teacher, but something that holds the arm about 1.6 cm over each goal it has come
    to rest at, for 1.6 s, wobbling 1.3 to 1.9 cm every 40 ms: as a Panda's stiff arm stood on
    the edge of lira's push distance while a leaning hand lifted a box off a stack, never
    past it for --push-time."""

    dt: float = 0.01
    #: When it began to hold the arm up.
    times: list[float] = field(default_factory=list)
    _goal: FloatArray | None = None
    _since: float | None = None

    def meant(self, carried: str, objects: Any, ee_in_object: FloatArray) -> FloatArray | None:
        return None

    def touch(
        self, t: float, goal: FloatArray | None, ee: FloatArray, at_rest: bool, meant: Any
    ) -> Touch:
        if goal is None:
            return Touch()
        if self._goal is None or np.linalg.norm(goal - self._goal) > 1e-6:
            self._goal, self._since = goal.copy(), None
        if self._since is None and at_rest:
            self._since = t
            self.times.append(t)
        if self._since is not None and t < self._since + 1.6:
            up = 0.019 if int((t - self._since) / 0.04) % 2 else 0.013
            return Touch(offset=np.array([0.0, 0.0, up]))
        return Touch()


@pytest.mark.slow
def test_in_move_mode_a_stiff_arm_held_at_rest_off_its_goal_is_no_move(
    lira: Lira, stacking: Path, tmp_path: Path
) -> None:
    # The arm rests 1.6 cm over each goal, past --push-distance on the mean but never for
    # --push-time: lira has not made it compliant, so the teacher has not let it go anywhere,
    # and that rest is no move. Taken for one, it would be a goal nobody meant.
    assert_no_move(lira, copy_task(stacking, tmp_path), Wobbles())


def assert_no_move(lira: Lira, task: Path, hand: Knocks | Wobbles) -> None:
    """Scenario 2 live in move mode with ``hand`` on the arm at every goal and no teacher:
    every answer a yes, the arm never made compliant, no move felt, every box stacked."""
    with sim_robot("scenario_2", teacher=hand, speed=0.6) as robot:
        result = run_live(lira, task, robot, "move")
        assert result.exit_code == 0, (result.stdout[-3000:], result.stderr)
        said = events(result.stdout)
        assert len(hand.times) >= 6
        assert [e for e in said if e["event"] == "moved" or e.get("action") == "comply"] == []
        assert said[-1]["event"] == "done"
        assert_stacked(robot)
    assert {h.answer.kind for h in load_model(task).history} == {"yes"}
