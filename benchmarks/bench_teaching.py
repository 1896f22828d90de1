"""The paper's user study and random scenes taught on the physical Panda, against the paper's
kinesthetic baseline.

1. A kinesthetic demonstration of scenario 1 is recorded on the physical arm
   (:mod:`lira_cli.robots.physics.kinesthetic`) and ``lira learn`` reads it.
2. For each feedback mode (label, push, move), on a fresh copy of that task, ``lira query
   --robot --execute`` (its own process) runs scenarios 2, 3 and 4 in a row against the
   simulated robot with ``--physics --franka`` (force noise 1 N, a bias), the scripted
   teacher meaning box 1 on 2, 3 on 4, 5 on 6 (``--put box_5``: box 5 where the
   demonstration put it, in the robot's coordinates, instead).
3. In push mode, ``--random N`` random scenes of the six boxes, a series of their own taught
   in a row on another fresh copy of the task.
4. ``--corrections N``: N random scenes in push mode, each on a fresh copy, the teacher
   meaning box 5 where the demonstration put it, on a stand (a block the task does not
   know) there: a force correction each, counted (felt by force, answered after the hand
   let go, phantom pushes).

What the paper claims, measured in simulated time (the physics' clock):

- wrong task reproductions: a box moved anywhere but on top of the box the teacher
  meant (more than 1 cm off, or tipped), as physics left it; a box never moved (the
  query stopped first) is said apart;
- the teacher's contact: seconds the hand's force was above 1 N, per correction;
- the teaching time: the demonstration, then every scene's query (corrections and
  executions), against a learner that is not ambiguity-aware (the paper's baseline):
  it starts from the same demonstration, in each scene picks one of each segment's valid
  candidates at random, and after a wrong reproduction receives a full demonstration of
  that scene (as long as the kinesthetic one) and learns from it. Its execution of a
  scene takes lira's time there less lira's waits for a yes (``--answer-wait`` a
  question); its time is the mean of ``--trials`` random runs. Beside it, the teacher's
  hands-on time: demonstrations and contact (lira), demonstrations (the baseline).

Run: ``python benchmarks/bench_teaching.py [--modes label push move] [--random 20]`` (needs
lira-cli[sim]; about a minute a scene).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from lira_cli.geometry.transforms import FloatArray
from lira_cli.model import load_model
from lira_cli.query import QuerySettings, Scene, Session, project_goals
from lira_cli.robots.hands import ScriptedTeacher
from lira_cli.robots.physics.kinesthetic import record
from lira_cli.robots.robot import FRANKA_TOPIC, SimRobot, stacking_intent
from lira_cli.robots.serve import demonstrated_spot
from lira_cli.sim import write_recording
from lira_cli.sim.tasks import BOX, TASKS, Layout, random_stacking
from lira_cli.study.simulate import WRONG
from lira_cli.study.teacher import TruthfulTeacher, meant_goal

TASK = TASKS["stacking"]
SCENARIOS = ("scenario_2", "scenario_3", "scenario_4")
LIRA = [sys.executable, "-m", "lira_cli"]
#: lira's flags here: goals approached from 10 cm above, reached within 1 cm (the impedance
#: controller holds some poses 6 mm off), the arm made compliant for a move, a yes after 2 s
#: untouched.
ANSWER_WAIT = 2.0
#: The paper's kinesthetic demonstrations "took about two minutes each time" (s).
PAPER_DEMO = 120.0
#: A goal this close (m) to the teacher's is right: a task learned from a kinesthetic
#: demonstration places a box where the teacher's hand put it then, a few mm off centre.
RIGHT = 0.02
FLAGS = [
    "--ee",
    FRANKA_TOPIC,
    "--approach",
    "0.1",
    "--compliance",
    "stiffness",
    "--reach-tolerance",
    "0.01",
]


@dataclass
class Hand:
    """How the move hand moves the arm: leaning with ``lean`` N at most (None: dragging it at
    its own pace), ``harder`` N/s more while the arm does not give (``ScriptedTeacher``)."""

    lean: float | None = None
    harder: float = 0.0


@dataclass
class Taught:
    """One scene taught: its layout, and what happened."""

    name: str
    layout: Layout
    put: list[str]
    seconds: float = 0.0
    questions: int = 0
    corrections: int = 0
    waits: int = 0
    contact: list[float] | None = None
    #: Each contact's largest and median hand force (N).
    forces: list[tuple[float, float]] | None = None
    #: How each push was felt (its signal); those answered before the hand let go; pushes
    #: felt that the teacher never gave.
    felt: list[str] | None = None
    early: int = 0
    phantom: int = 0
    #: Move feedback: how often lira made the arm compliant (a hand felt).
    complied: int = 0
    wrong: list[str] | None = None
    left: list[str] | None = None
    exit: int = 0
    error: str = ""
    pace: float = 0.0


#: A block (a box the task does not know) standing where the demonstration's box 6 stood, for
#: box 5 to be put on where the demonstration put it: a box let go there with nothing under it
#: would fall 5 cm to the table.
STAND = "stand"


def with_stand(layout: Layout) -> Layout:
    """``layout`` and, for box 5, a stand where the demonstration put it."""
    under = TASKS["stacking"].demos[0][stacking_intent()["box_5"]]
    return {**layout, STAND: np.array(under, dtype=np.float64)}


def placed(robot: SimRobot, layout: Layout, put: list[str]) -> tuple[list[str], list[str]]:
    """The boxes moved somewhere the teacher did not mean (on top of the box meant, 1 cm,
    upright; or, put where the demonstration put them, on the table there): wrong task
    reproductions; and the boxes never moved (the query stopped before them)."""
    wrong, left = [], []
    for top, bottom in stacking_intent().items():
        pose = robot.objects[top]
        if np.linalg.norm(pose[:3, 3] - layout[top][:3, 3]) < 0.01:
            left.append(top)
            continue
        if top in put:
            spot = demonstrated_spot(top)
            floor = float(layout[STAND][2, 3]) if STAND in layout else 0.0
            right = (
                np.linalg.norm(pose[:2, 3] - spot[:2]) <= 0.01
                and abs(pose[2, 3] - floor - BOX) <= 0.003
            )
        else:
            meant = robot.objects[bottom][:3, 3] + [0.0, 0.0, BOX]
            right = bool(np.linalg.norm(pose[:3, 3] - meant) <= 0.01)
        if not right or pose[2, 2] < 0.99:
            wrong.append(top)
    return wrong, left


def judged(robot: SimRobot, layout: Layout, event: dict[str, Any], right: float) -> str:
    """A label teacher's answer to ``event`` (an ``ask``), the arm at the proposal: yes when
    it is where the teacher means, within ``right``: on top of the box meant for the box
    carried, or, for a grasp, over the next box to carry (the first not yet moved)."""
    goal = np.array(event["goal"]["position"])
    meant = robot.meant()
    if meant is not None:
        return "yes" if np.linalg.norm(goal - meant) <= right else "no"
    unmoved = [
        top
        for top in stacking_intent()
        if np.linalg.norm(robot.objects[top][:3, 3] - layout[top][:3, 3]) < 0.01
    ]
    box = robot.objects[unmoved[0]][:3, 3] if unmoved else None
    near = box is not None and np.linalg.norm(goal[:2] - box[:2]) <= right
    return "yes" if near else "no"


def query(task: Path, robot: SimRobot, mode: str, layout: Layout) -> tuple[int, list[str], str]:
    """``lira query --robot`` on ``task`` against ``robot``: its exit code, its protocol
    lines and its stderr; in label mode, each question answered as :func:`judged` says."""
    command = [
        *LIRA, "query", str(task), "--scene", robot.address, "--robot", robot.address,
        "--execute", "--feedback", mode, "--protocol", "jsonl", *FLAGS,
    ]  # fmt: skip
    if mode != "label":
        done = subprocess.run(
            command, capture_output=True, text=True, stdin=subprocess.DEVNULL, check=False
        )
        return done.returncode, done.stdout.splitlines(), done.stderr
    process = subprocess.Popen(
        command, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    assert process.stdin is not None
    assert process.stdout is not None
    said = []
    for line in process.stdout:
        said.append(line)
        event = json.loads(line)
        if event["event"] == "ask":
            answer = judged(robot, layout, event, RIGHT)
            process.stdin.write(json.dumps({"answer": answer}) + "\n")
            process.stdin.flush()
    process.stdin.close()
    assert process.stderr is not None
    stderr = process.stderr.read()
    return process.wait(), said, stderr


def teach(
    task: Path, mode: str, scene: Taught, pictures: Path | None = None, hand: Hand | None = None
) -> None:
    """One scene of ``task`` taught live on the physical robot (the task file learns); its
    picture at the end in ``pictures``; the move hand as ``hand`` says (default: dragging)."""
    hand = hand or Hand()
    put = scene.put
    hands = "none" if mode == "label" else mode
    teacher = ScriptedTeacher(
        stacking_intent(), hands,  # type: ignore[arg-type]
        spots={box: demonstrated_spot(box) for box in put}, right=RIGHT,
        lean=hand.lean, harder=hand.harder,
    )  # fmt: skip
    robot = SimRobot(
        scene.layout, teacher=teacher, franka=True, force_noise=1.0,
        force_bias=(1.5, -2.0, 3.0), physics=True,
    )  # fmt: skip
    try:
        started = robot.physical.panda.time
        code, lines, stderr = query(task, robot, mode, scene.layout)
        scene.seconds = robot.physical.panda.time - started
        events = [json.loads(line) for line in lines]
        scene.questions = int(events[-1].get("questions") or 0) if events else 0
        scene.corrections = sum(e["event"] in ("push", "moved") for e in events)
        scene.felt = [e["signal"] for e in events if e["event"] == "push"]
        # A push answered while the hand was still on the arm: a goal sent during it.
        scene.early = sum(
            any(start <= t <= end for t in robot.arm.goal_times) for start, end in teacher.pushes
        )
        scene.phantom = max(0, len(scene.felt) - len(teacher.pushes))
        scene.complied = sum(e["event"] == "action" and e["action"] == "comply" for e in events)
        # A yes on the arm is the hand's absence for --answer-wait; at the terminal, a word.
        scene.waits = 0 if mode == "label" else scene.questions - scene.corrections
        contacts = robot.physical.contacts()
        scene.contact = [end - start for start, end, _ in contacts]
        forces = np.array(robot.physical.hand).reshape(-1, 2)
        scene.forces = [
            (peak, float(np.median(forces[(forces[:, 0] >= start) & (forces[:, 0] < end), 1])))
            for start, end, peak in contacts
        ]
        scene.wrong, scene.left = placed(robot, scene.layout, put)
        scene.exit, scene.pace = code, robot.slowest
        scene.error = stderr.strip().splitlines()[-1] if code else ""
        if pictures is not None:
            robot.picture(pictures / f"{mode}-{scene.name.replace(' ', '-')}.png")
    finally:
        robot.stop()


def _meaning(put: list[str]) -> dict[int, list[str]]:
    """What the teacher means, segment by segment (box 5 put as demonstrated: the base)."""
    meant = dict(enumerate(TASK.answer, start=1))
    if "box_5" in put:
        meant[6] = [TASK.base]
    return meant


def _poses_at(
    model: Any, layout: Layout, meant: dict[int, list[str]]
) -> list[dict[str, FloatArray]]:
    """The frames' poses at each segment of a scene executed as the teacher means."""
    scene = Scene("bench", model.base_frame, {model.base_frame: np.eye(4), **layout})
    teacher = TruthfulTeacher(meant, "label", 0.01)
    session = Session(model, scene, QuerySettings(feedback="label", rules=False))
    session.start()
    while session.pending is not None:
        session.answer(teacher.answer(session, session.pending))
    return list(session.scene_at)


def baseline(
    demo: Path, scenes: list[Taught], meant: dict[int, list[str]], demo_seconds: float,
    trials: int, folder: Path,
) -> tuple[float, float]:  # fmt: skip
    """The baseline's mean teaching time over ``trials`` runs, and its mean number of
    demonstrations (the first included)."""
    rng = np.random.default_rng(2020)
    models: dict[tuple[int, ...], Any] = {}

    def learned(given: tuple[int, ...]) -> Any:
        if given not in models:
            demos = [demo]
            for i in given:
                path = folder / f"baseline-{scenes[i].name.replace(' ', '-')}.mcap"
                if not path.exists():
                    timeline = TASK.timeline(scenes[i].layout, 3000 + i, 1_767_300_000.0 + 600 * i)
                    write_recording(path, TASK.record(timeline), "mcap")
                demos.append(path)
            out = folder / f"baseline-{id(scenes)}-{'-'.join(map(str, given)) or 'first'}.json"
            subprocess.run(
                [*LIRA, "learn", *map(str, demos), "-o", str(out), "--force"],
                check=True, capture_output=True,
            )  # fmt: skip
            models[given] = load_model(out)
        return models[given]

    times, counts = [], []
    for _ in range(trials):
        given: tuple[int, ...] = ()
        total = demo_seconds
        for i, scene in enumerate(scenes):
            model = learned(given)
            poses = _poses_at(model, scene.layout, meant)
            wrong = False
            for k, segment in enumerate(model.segments):
                goal = meant_goal(model, k + 1, meant[k + 1], poses[k])
                valid = segment.valid()
                positions, _, available = project_goals(valid, poses[k], model.base_frame)
                pick = rng.choice(np.flatnonzero(available))
                wrong |= goal is None or float(np.linalg.norm(positions[pick] - goal)) > WRONG
            total += scene.seconds - ANSWER_WAIT * scene.waits
            if wrong:
                total += demo_seconds
                given = (*given, i)
        times.append(total)
        counts.append(1 + len(given))
    return float(np.mean(times)), float(np.mean(counts))


def report(title: str, scenes: list[Taught]) -> None:
    print(title)
    for s in scenes:
        contact = (
            ", ".join(
                f"{c:.1f} s, {peak:.0f} N at most, {median:.1f} N median"
                for c, (peak, median) in zip(s.contact or [], s.forces or [], strict=True)
            )
            or "none"
        )
        print(
            f"  {s.name}: exit {s.exit}, {s.questions} questions, {s.corrections} corrections "
            f"(contact: {contact}), {s.seconds:.0f} s, slowest {s.pace:.2f}x real time"
            + (f", wrongly placed: {', '.join(s.wrong)}" if s.wrong else "")
            + (f", not placed: {', '.join(s.left)}" if s.left else "")
            + (f" ({s.error})" if s.error else "")
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0] if __doc__ else None)
    parser.add_argument(
        "--modes", nargs="*", default=["label", "push", "move"], choices=["label", "push", "move"]
    )
    parser.add_argument(
        "--put", nargs="*", default=[], metavar="BOX",
        help="the teacher puts these where the demonstration put them in the base frame (a "
        "correction in the first scene; scenario 3 has box 2 on box 5's spot)",
    )  # fmt: skip
    parser.add_argument("--random", type=int, default=20, help="random scenes in push mode")
    parser.add_argument(
        "--corrections", type=int, default=0, metavar="N",
        help="N random scenes in push mode, each on a fresh copy of the task, the teacher "
        "meaning box 5 where the demonstration put it (on a stand there, kept free): a force "
        "correction each, counted",
    )  # fmt: skip
    parser.add_argument(
        "--corrections-mode", choices=["push", "move"], default="push",
        help="the feedback of the --corrections scenes (move: with --lean, a leaning hand)",
    )  # fmt: skip
    parser.add_argument("--trials", type=int, default=200, help="random runs of the baseline")
    parser.add_argument(
        "--lean", type=float, metavar="N",
        help="the move hand leans on the arm with N newtons at most and moves on as the arm "
        "gives (default: it drags the arm at its own pace, as hard as that takes)",
    )  # fmt: skip
    parser.add_argument(
        "--harder", type=float, default=0.0, metavar="N_PER_S",
        help="with --lean, where the arm does not give (a box pressed on another), the hand "
        "leans this much harder each second until it does",
    )  # fmt: skip
    parser.add_argument(
        "--pictures", type=Path, metavar="DIR", help="a PNG of each scene as it ended, here"
    )
    parser.add_argument(
        "--paper-pace", action="store_true",
        help=f"also a demonstration led as slowly as the paper's ({PAPER_DEMO:.0f} s): the "
        "same series, timed with it",
    )  # fmt: skip
    args = parser.parse_args()
    hand = Hand(args.lean, args.harder)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        demo, learned, demo_seconds = demonstrated(folder, "demo", 1.0)
        print(f"kinesthetic demonstration of scenario 1: {demo_seconds:.1f} s (simulated)")
        demos = [demo_seconds]
        if args.paper_pace:
            pace = PAPER_DEMO / demo_seconds
            _, slow, seconds = demonstrated(folder, "slow", pace)
            same = taught(slow) == taught(learned)
            print(
                f"led {pace:.2f}x as slowly: {seconds:.1f} s, "
                + ("the same task learned" if same else "ANOTHER TASK LEARNED: not timed")
            )
            demos += [seconds] if same else []
        rows = []
        series = [(mode, "user study", [Taught(n, TASK.scenes[n], args.put) for n in SCENARIOS])
                  for mode in args.modes]  # fmt: skip
        if args.random:
            # Random scenes, a series of their own from the demonstration: every box on the
            # one meant (the demonstration's spot for box 5 may be taken by another box).
            rng = np.random.default_rng(27)
            scenes = [
                Taught(f"random {i + 1}", random_stacking(rng), []) for i in range(args.random)
            ]
            series.append(("push", "random scenes", scenes))
        if args.corrections:
            corrected(learned, folder, args.corrections, args.pictures, args.corrections_mode, hand)
        for mode, label, scenes in series:
            task = folder / f"{mode}-{label.replace(' ', '-')}.json"
            task.write_bytes(learned.read_bytes())
            for scene in scenes:
                teach(task, mode, scene, args.pictures, hand)
            put = ", ".join(scenes[0].put) or "nothing"
            report(f"{mode}, {label}, the teacher putting {put} elsewhere:", scenes)
            for seconds in demos:
                base, given = baseline(
                    demo, scenes, _meaning(scenes[0].put), seconds, args.trials, folder
                )
                rows.append(Row(mode, label, scenes, seconds, base, given))
        print()
        print(
            "mode | scenes | demonstration (s) | wrong reproductions | longest contact | "
            "lira (s) | baseline (s) | lira / baseline | baseline demonstrations | teacher's "
            "hands on the arm: lira, baseline (s)"
        )
        for row in rows:
            print(row)


@dataclass
class Row:
    """One line of the table: a series taught, timed with a demonstration of ``demo`` s."""

    mode: str
    label: str
    scenes: list[Taught]
    demo: float
    baseline: float
    demos: float

    def __str__(self) -> str:
        lira = self.demo + sum(s.seconds for s in self.scenes)
        wrong = sum(len(s.wrong or []) for s in self.scenes)
        contact = [c for s in self.scenes for c in s.contact or []]
        hands = self.demo + sum(contact)
        return (
            f"{self.mode} | {self.label} ({len(self.scenes)}) | {self.demo:.0f} | {wrong} | "
            f"{max(contact, default=0.0):.1f} s | {lira:.0f} | {self.baseline:.0f} | "
            f"{lira / self.baseline:.2f} | {self.demos:.2f} | {hands:.0f}, "
            f"{self.demos * self.demo:.0f}"
        )


def corrected(
    learned: Path,
    folder: Path,
    n: int,
    pictures: Path | None,
    mode: str = "push",
    hand: Hand | None = None,
) -> None:
    """``n`` corrections on the physical arm: random scenes, each taught in ``mode`` (push or
    move, the move hand as ``hand`` says) on a fresh copy of ``learned`` by a
    teacher who means box 5 where the demonstration put it, on a stand there (segment 6's
    first proposal, on box 6, is wrong); said: how each push was felt, whether its answer
    came after the hand let go, phantom pushes, how often the arm was made compliant, contact."""
    spot = demonstrated_spot("box_5")
    rng = np.random.default_rng(2020)
    scenes = [
        Taught(
            f"corrected {i + 1}",
            with_stand(random_stacking(rng, free=(spot[0], spot[1]))),
            ["box_5"],
        )
        for i in range(n)
    ]
    for scene in scenes:
        task = folder / "corrected.json"
        task.write_bytes(learned.read_bytes())
        teach(task, mode, scene, pictures, hand)
    report(f"{mode}, a correction each, the teacher putting box_5 elsewhere:", scenes)
    pushes = sum(len(s.felt or []) for s in scenes)
    by_force = sum((s.felt or []).count("force") for s in scenes)
    contact = [c for s in scenes for c in s.contact or []]
    print(
        f"corrections: {sum(s.corrections for s in scenes)} in {n} scenes; pushes felt "
        f"{pushes} ({by_force} by force), answered after the hand let go "
        f"{pushes - sum(s.early for s in scenes)}, phantom pushes "
        f"{sum(s.phantom for s in scenes)}; made compliant {sum(s.complied for s in scenes)} "
        f"times; contact {min(contact, default=0):.1f} to "
        f"{max(contact, default=0):.1f} s; wrong reproductions "
        f"{sum(len(s.wrong or []) for s in scenes)}, scenes stopped "
        f"{sum(s.exit != 0 for s in scenes)}"
    )


def demonstrated(folder: Path, name: str, pace: float) -> tuple[Path, Path, float]:
    """A kinesthetic demonstration of scenario 1 led at ``pace``, and the task learned from
    it: the recording, the task file, the demonstration's length (s)."""
    demo = folder / f"{name}.mcap"
    timeline = record(demo, "mcap", pace=pace)
    learned = folder / f"{name}.json"
    subprocess.run([*LIRA, "learn", str(demo), "-o", str(learned)], check=True, capture_output=True)
    return demo, learned, float(timeline.times[-1] - timeline.times[0])


def taught(task: Path) -> list[tuple[str, list[list[str]]]]:
    """What a task learned, as a query uses it: each segment's action and valid candidates."""
    model = load_model(task)
    return [(s.action_at_end, sorted(c.frames for c in s.valid())) for s in model.segments]


if __name__ == "__main__":
    main()
