"""``lira query``: projection, grouping, the three feedback modes, and knowledge across scenes."""

from __future__ import annotations

import itertools
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from lira_cli.demo.roles import RoleSpec
from lira_cli.model import Answer, load_model
from lira_cli.query import (
    Ask,
    Invalid,
    QuerySettings,
    Resolved,
    Session,
    group_goals,
    project_goals,
)
from lira_cli.query.scene import load_scene
from lira_cli.sim.tasks import TASKS
from tests import teacher
from tests.support import SAMPLES, Lira, copy_task, load


def truth(name: str) -> dict[int, list[str]]:
    return dict(enumerate(TASKS[name].answer, start=1))


def session(task: Path, name: str, scene: str, mode: str = "label", **settings: Any) -> Session:
    model = load_model(task)
    return Session(
        model,
        load_scene(SAMPLES / name / "scenes" / f"{scene}.json", RoleSpec()),
        QuerySettings(feedback=mode, **settings),
    )  # type: ignore[arg-type]


def assert_truthful_plan(s: Session, name: str) -> None:
    """A truthful teacher never lets a wrong goal be resolved."""
    for step in s.plan:
        assert step.status == "resolved"
        assert truth(name)[step.index] in step.frames, (step.index, step.frames)


# --- Projection and grouping ------------------------------------------------


def test_a_pair_goal_keeps_its_proportion_and_offset(learned: dict[str, Path]) -> None:
    model = load_model(learned["cucumber_box"])
    pair = next(c for c in model.segments[1].candidates if c.frames == ["box_left", "box_right"])
    left, right = np.eye(4), np.eye(4)
    right[:3, 3] = (0.6, 0.0, 0.0)  # three times the 0.2 m of the demonstration

    positions, _, available = project_goals(
        [pair], {"box_left": left, "box_right": right}, "panda_link0"
    )

    assert available[0]
    assert positions[0] == pytest.approx([0.3, 0.0, -0.02], abs=0.005)


def test_goals_group_by_connected_components() -> None:
    positions = np.array([[0.0, 0, 0], [0.04, 0, 0], [0.08, 0, 0], [1.0, 0, 0]])
    quats = np.tile([0.0, 0.0, 0.0, 1.0], (4, 1))

    # a-b and b-c are within 5 cm, a-c is not: still one group.
    assert group_goals(positions, quats, 0.05).tolist() == [0, 0, 0, 1]
    assert group_goals(positions, quats, 0.01).tolist() == [0, 1, 2, 3]
    turned = quats.copy()
    turned[1] = (0.0, 0.0, np.sin(0.5), np.cos(0.5))  # 1 rad about z
    assert group_goals(positions, turned, 0.05, angle=0.2).tolist() == [0, 1, 2, 3]


# --- The paper's validation tasks -------------------------------------------


def test_cup_moved_off_the_coaster_needs_no_question_for_the_grasp(
    learned: dict[str, Path],
) -> None:
    s = session(learned["cup"], "cup", "cup_moved")

    events = s.start()

    resolved = [e for e in events if isinstance(e, Resolved)]
    assert resolved[0].segment == 1
    assert resolved[0].asked is False
    assert resolved[0].group == [["cup"]]
    # The cup's new place, not the coaster's.
    cup = load_scene(SAMPLES / "cup" / "scenes" / "cup_moved.json", RoleSpec()).frames["cup"]
    assert np.linalg.norm(np.array(resolved[0].goal.position) - cup[:3, 3]) < 0.04
    assert s.questions == 0


@pytest.mark.parametrize("mode", ["label", "push", "move"])
def test_box_stacking_asks_only_once_the_stack_is_broken(
    learned: dict[str, Path], mode: str
) -> None:
    model = load_model(learned["boxes"])
    asked = []
    for scene in ("stack_moved", "stack_broken", "broken_again"):
        s = Session(
            model,
            load_scene(SAMPLES / "boxes" / "scenes" / f"{scene}.json", RoleSpec()),
            QuerySettings(feedback=mode),
        )
        asked.append(teacher.run(s, truth("boxes"), mode))
        assert_truthful_plan(s, "boxes")
        model = s.model

    assert asked == [0, 1, 0]
    assert [c.frames for c in model.segments[1].valid()] == [["box_orange"]]


@pytest.mark.parametrize(("mode", "questions"), [("label", 8), ("push", 4), ("move", 2)])
def test_fruit_into_four_crates(learned: dict[str, Path], mode: str, questions: int) -> None:
    s = session(learned["fruit"], "fruit", "crates_shuffled", mode)

    assert teacher.run(s, truth("fruit"), mode) == questions

    assert_truthful_plan(s, "fruit")
    # In segment 2 the right crate is the last one label proposes: five no's.
    place = [h for h in s.model.history if h.segment == 2]
    assert len(place) == {"label": 5, "push": 2, "move": 1}[mode]


def test_push_and_move_need_fewer_questions_than_label(learned: dict[str, Path]) -> None:
    counts = {
        mode: teacher.run(
            session(learned["fruit"], "fruit", "crates_shuffled", mode), truth("fruit"), mode
        )
        for mode in ("label", "push", "move")
    }

    assert counts["move"] < counts["push"] < counts["label"]


@pytest.mark.parametrize(("mode", "questions"), [("label", 3), ("push", 2), ("move", 1)])
def test_cucumber_between_two_edges_generalises_to_other_boxes(
    learned: dict[str, Path], mode: str, questions: int
) -> None:
    first = session(learned["cucumber_box"], "cucumber_box", "bigger_box", mode)

    assert teacher.run(first, truth("cucumber_box"), mode) == questions
    assert first.plan[1].frames == [["box_left", "box_right"]]
    assert [c.frames for c in first.model.segments[1].valid()] == [["box_left", "box_right"]]

    second = Session(
        first.model,
        load_scene(SAMPLES / "cucumber_box" / "scenes" / "other_box.json", RoleSpec()),
        QuerySettings(feedback=mode),
    )  # type: ignore[arg-type]
    assert teacher.run(second, truth("cucumber_box"), mode) == 0
    goal = np.array(second.plan[1].goal.position)
    scene = load_scene(SAMPLES / "cucumber_box" / "scenes" / "other_box.json", RoleSpec()).frames
    middle = (scene["box_left"][:3, 3] + scene["box_right"][:3, 3]) / 2
    assert np.linalg.norm(goal[:2] - middle[:2]) < 0.01


@pytest.mark.parametrize("name", ["cup", "boxes", "fruit"])
@pytest.mark.parametrize("mode", ["label", "push", "move"])
def test_knowledge_grows_across_scenes(learned: dict[str, Path], name: str, mode: str) -> None:
    model = load_model(learned[name])
    scenes = list(TASKS[name].scenes)
    scenes += scenes[:1]  # and once more where it started
    counts = [[len(s.valid()) for s in model.segments]]
    for scene in scenes:
        s = Session(
            model,
            load_scene(SAMPLES / name / "scenes" / f"{scene}.json", RoleSpec()),
            QuerySettings(feedback=mode),
        )  # type: ignore[arg-type]
        teacher.run(s, truth(name), mode)
        assert_truthful_plan(s, name)
        model = s.model
        counts.append([len(seg.valid()) for seg in model.segments])
        for index, right in truth(name).items():
            assert right in [c.frames for c in model.segments[index - 1].valid()]
    for before, after in itertools.pairwise(counts):
        assert all(a <= b for a, b in zip(after, before, strict=True))


# --- Answers ----------------------------------------------------------------


def broken(learned: dict[str, Path], mode: str = "label", **settings: Any) -> Session:
    s = session(learned["boxes"], "boxes", "stack_broken", mode, **settings)
    events = s.start()
    assert isinstance(events[-1], Ask)
    return s


def test_label_no_eliminates_the_proposed_group_only(learned: dict[str, Path]) -> None:
    s = broken(learned)
    assert s.pending.group == [["box_green"]]

    events = s.answer(Answer(kind="no"))

    assert [type(e) for e in events][:1] == [Resolved]
    entry = s.model.history[-1]
    assert entry.answer.kind == "no"
    assert entry.proposed == [["box_green"]]
    assert entry.eliminated == [["box_green"]]
    assert entry.scene.endswith("stack_broken.json")
    assert entry.feedback == "label"
    green = next(c for c in s.model.segments[1].candidates if c.frames == ["box_green"])
    assert (green.status, green.reason) == ("eliminated", "feedback")


def test_a_push_the_wrong_way_is_refused_and_changes_nothing(learned: dict[str, Path]) -> None:
    s = broken(learned, "push")
    orange = np.array(teacher.true_goal(s, ["box_orange"]))
    away = tuple(float(v) for v in np.array(s.pending.goal.position) - orange)

    events = s.answer(Answer(kind="push", direction=away))

    assert isinstance(events[0], Invalid)
    assert "direction" in events[0].message
    assert events[1] == s.pending
    assert s.model.history == []
    assert [type(e) for e in s.answer(Answer(kind="push", direction=(0.0, 0.0, 0.0)))] == [
        Invalid,
        Ask,
    ]


def test_a_move_far_from_every_goal_asks_again(learned: dict[str, Path]) -> None:
    s = broken(learned, "move")

    events = s.answer(Answer(kind="move", position=(2.0, 2.0, 2.0)))

    assert isinstance(events[0], Invalid)
    assert "no candidate goal within 0.100 m" in events[0].message
    assert s.pending is not None
    assert s.model.history == []
    orange = teacher.true_goal(s, ["box_orange"])
    events = s.answer(Answer(kind="move", position=tuple(float(v) + 0.03 for v in orange)))
    assert isinstance(events[0], Resolved)
    assert events[0].group == [["box_orange"]]


def test_skip_leaves_the_segment_unresolved_and_learns_nothing(learned: dict[str, Path]) -> None:
    s = broken(learned)

    events = s.answer(Answer(kind="skip"))

    assert events[0] == Resolved(segment=2, group=None, goal=None, asked=True)
    assert s.plan[1].status == "unresolved"
    assert s.model.history[-1].eliminated == []
    assert len(s.model.segments[1].valid()) == 2


# --- The command ------------------------------------------------------------


def test_text_prompt_with_plain_lines(lira: Lira, learned: dict[str, Path], tmp_path: Path) -> None:
    task = copy_task(learned["boxes"], tmp_path)
    scene = SAMPLES / "boxes" / "scenes" / "stack_broken.json"

    result = lira(
        "query", task, "--scene", scene, "--plan", tmp_path / "plan.json", stdin="what\nhelp\nn\n"
    )

    assert result.exit_code == 0, result.stderr
    out = result.stdout
    assert "segment 1: resolved without a question" in out
    assert "segment 2 (ends with release): is this the goal?" in out
    assert "it depends on: box_green" in out
    assert "1 other group of candidates remains" in out
    assert "top view" in out
    assert "unknown answer 'what'" in out
    assert "push DX DY DZ" in out  # the help
    assert "segment 2: resolved after asking" in out
    assert "1 question; wrote" in result.stderr
    assert [
        c["frames"] for c in load(task)["segments"][1]["candidates"] if c["status"] == "valid"
    ] == [["box_orange"]]
    plan = load(tmp_path / "plan.json")
    assert [s["status"] for s in plan["segments"]] == ["resolved", "resolved"]
    assert plan["segments"][1]["frames"] == [["box_orange"]]
    assert plan["segments"][1]["asked"] is True
    inspect = lira("inspect", task)
    assert "history" in inspect.stdout
    assert "box_green" in inspect.stdout


def test_end_of_input_is_quit_and_writes_nothing(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    task = copy_task(learned["boxes"], tmp_path)
    before = task.read_bytes()
    scene = SAMPLES / "boxes" / "scenes" / "stack_broken.json"

    for text in ("", "quit\n"):
        result = lira("query", task, "--scene", scene, "--plan", tmp_path / "plan.json", stdin=text)
        assert result.exit_code == 130
        assert "nothing written" in result.stderr
        assert task.read_bytes() == before
        assert not (tmp_path / "plan.json").exists()


def jsonl(lira: Lira, args: list[Any], answers: list[Any]) -> tuple[Any, list[dict[str, Any]]]:
    text = "".join((a if isinstance(a, str) else json.dumps(a)) + "\n" for a in answers)
    result = lira("query", *args, "--protocol", "jsonl", stdin=text)
    return result, [json.loads(line) for line in result.stdout.splitlines()]


def test_jsonl_protocol_lines_are_spelled_as_documented(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    task = copy_task(learned["boxes"], tmp_path)
    scene = SAMPLES / "boxes" / "scenes" / "stack_broken.json"

    result, events = jsonl(
        lira, [task, "--scene", scene], ["{broken", {"answer": "maybe"}, {"answer": "no"}]
    )

    assert result.exit_code == 0, result.stderr
    assert [e["event"] for e in events] == [
        "resolved",
        "ask",
        "invalid",
        "ask",
        "invalid",
        "ask",
        "resolved",
        "done",
    ]
    ask = events[1]
    assert set(ask) == {"event", "segment", "action", "goal", "group", "groups_left", "feedback"}
    assert (ask["segment"], ask["action"], ask["group"], ask["groups_left"], ask["feedback"]) == (
        2,
        "release",
        [["box_green"]],
        2,
        "label",
    )
    assert set(ask["goal"]) == {"position", "orientation"}
    assert events[3] == ask  # the same question again
    assert "not valid JSON" in events[2]["message"]
    assert events[6] == {
        "event": "resolved",
        "segment": 2,
        "group": [["box_orange"]],
        "goal": events[6]["goal"],
        "asked": True,
    }
    assert events[0]["asked"] is False
    assert events[-1] == {"event": "done", "questions": 1, "written": str(task)}


def test_jsonl_refuses_malformed_answers(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    task = copy_task(learned["boxes"], tmp_path)
    scene = SAMPLES / "boxes" / "scenes" / "stack_broken.json"
    bad = [
        {"answer": "push", "direction": [0, 0, 0]},
        {"answer": "push", "direction": [1, 2]},
        {"answer": "move", "position": [0.5, "NaN", 0.1]},
        '{"answer": "move", "position": [0.5, NaN, 0.1]}',
        {"answer": "yes", "extra": 1},
        [1, 2, 3],
    ]

    result, events = jsonl(
        lira,
        [task, "--scene", scene, "--feedback", "push", "--dry-run"],
        [*bad, {"answer": "quit"}],
    )

    assert result.exit_code == 130
    invalid = [e for e in events if e["event"] == "invalid"]
    assert len(invalid) == len(bad)
    assert "non-zero length" in invalid[0]["message"]
    assert "three finite numbers" in invalid[2]["message"]
    assert "three finite numbers" in invalid[3]["message"]
    assert events[-1] == {"event": "done", "questions": 1, "written": None}
    assert "Traceback" not in result.stderr


def test_dry_run_and_out(lira: Lira, learned: dict[str, Path], tmp_path: Path) -> None:
    task = copy_task(learned["boxes"], tmp_path)
    before = task.read_bytes()
    scene = SAMPLES / "boxes" / "scenes" / "stack_broken.json"

    result, events = jsonl(lira, [task, "--scene", scene, "--dry-run"], [{"answer": "no"}])
    assert result.exit_code == 0
    assert events[-1]["written"] is None
    assert task.read_bytes() == before

    other = tmp_path / "other.json"
    result, events = jsonl(lira, [task, "--scene", scene, "--out", other], [{"answer": "no"}])
    assert events[-1]["written"] == str(other)
    assert task.read_bytes() == before
    assert len(load(other)["history"]) == 1


def test_a_scene_recording_and_at(lira: Lira, learned: dict[str, Path], tmp_path: Path) -> None:
    task = copy_task(learned["boxes"], tmp_path)
    recording = SAMPLES / "boxes" / "scenes" / "stack_moved.bag"

    result, events = jsonl(lira, [task, "--scene", recording, "--at", "0.5"], [])

    assert result.exit_code == 0, result.stderr
    assert [e["event"] for e in events] == ["resolved", "resolved", "done"]
    assert events[-1] == {"event": "done", "questions": 0, "written": None}
    result = lira("query", task, "--scene", recording, "--at", "99")
    assert result.exit_code == 2
    assert "outside the recording" in result.stderr


def test_missing_scene_frames_are_a_warning_until_a_segment_has_none(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    task = copy_task(learned["boxes"], tmp_path)
    full = json.loads((SAMPLES / "boxes" / "scenes" / "stack_broken.json").read_text())
    without_green = dict(
        full,
        frames={k: v for k, v in full["frames"].items() if k != "box_green"}
        | {"lamp": full["frames"]["box_green"]},
    )
    scene = tmp_path / "scene.json"
    scene.write_text(json.dumps(without_green))

    result, events = jsonl(lira, [task, "--scene", scene], [])
    assert result.exit_code == 0, result.stderr
    assert "box_green are not in the scene" in result.stderr
    assert "lamp are not in the task; ignored" in result.stderr
    assert [e["event"] for e in events] == [
        "resolved",
        "resolved",
        "done",
    ]  # only box_orange was left

    without_black = dict(full, frames={k: v for k, v in full["frames"].items() if k != "box_black"})
    scene.write_text(json.dumps(without_black))
    result = lira("query", task, "--scene", scene, "--protocol", "jsonl")
    assert result.exit_code == 1
    assert "segment 1 has no valid candidate in this scene" in result.stderr


@pytest.mark.parametrize(
    ("content", "fragment"),
    [
        ("{not json", "not valid JSON"),
        (json.dumps({"frames": {}}), "base_frame"),
        (
            json.dumps(
                {
                    "base_frame": "panda_link0",
                    "frames": {"box_black": {"position": [0, 0], "orientation": [0, 0, 0, 1]}},
                }
            ),
            "frames.box_black.position",
        ),
        (
            json.dumps(
                {
                    "base_frame": "panda_link0",
                    "frames": {"lamp": {"position": [0, 0, 0], "orientation": [0, 0, 0, 1]}},
                }
            ),
            "names none of the task's frames",
        ),
        (
            json.dumps(
                {
                    "base_frame": "world",
                    "frames": {"box_black": {"position": [0, 0, 0], "orientation": [0, 0, 0, 1]}},
                }
            ),
            "in 'world' but the task is in 'panda_link0'",
        ),
        (
            json.dumps(
                {
                    "base_frame": "panda_link0",
                    "frames": {"box_black": {"position": [0, 0, 0], "orientation": [0, 0, 0, 0]}},
                }
            ),
            "not all zeros",
        ),
    ],
)
def test_bad_scenes(
    lira: Lira, learned: dict[str, Path], tmp_path: Path, content: str, fragment: str
) -> None:
    task = copy_task(learned["boxes"], tmp_path)
    before = task.read_bytes()
    scene = tmp_path / "scene.json"
    scene.write_text(content)

    result = lira("query", task, "--scene", scene)

    assert result.exit_code == 1
    assert fragment in result.stderr
    assert "Traceback" not in result.stderr
    assert task.read_bytes() == before


def test_bad_query_input(lira: Lira, learned: dict[str, Path], tmp_path: Path) -> None:
    task = copy_task(learned["boxes"], tmp_path)
    scene = SAMPLES / "boxes" / "scenes" / "stack_broken.json"
    (tmp_path / "notatask.json").write_text(json.dumps({"hello": 1}))

    assert lira("query", task).exit_code == 2
    assert "--scene is required" in lira("query", task).stderr
    result = lira("query", tmp_path / "notatask.json", "--scene", scene)
    assert result.exit_code == 1
    assert "not a valid lira task file" in result.stderr
    result = lira("query", task, "--scene", tmp_path / "nowhere.json")
    assert result.exit_code == 2
    result = lira("query", task, "--scene", scene, "--grouping-distance", "0")
    assert result.exit_code == 2
    result = lira("query", task, "--scene", SAMPLES / "cup" / "scenes" / "cup_moved.mcap")
    assert result.exit_code == 1
    assert "names none of the task's frames" in result.stderr


def _text_line(answer: Answer) -> str:
    if answer.kind == "push":
        return "push " + " ".join(f"{v:.6f}" for v in answer.direction or ())
    if answer.kind == "move":
        return "move " + " ".join(f"{v:.6f}" for v in answer.position or ())
    return {"yes": "y", "no": "n", "skip": "skip"}[answer.kind]


@pytest.mark.parametrize(("mode", "questions"), [("label", 8), ("push", 4), ("move", 2)])
def test_the_text_prompt_asks_as_many_questions_as_the_session(
    lira: Lira, learned: dict[str, Path], tmp_path: Path, mode: str, questions: int
) -> None:
    # The truthful teacher's answers, worked out on the session itself...
    s = session(learned["fruit"], "fruit", "crates_shuffled", mode)
    s.start()
    lines = []
    while s.pending is not None:
        reply = teacher.answer(s, s.pending, truth("fruit"), mode)
        lines.append(_text_line(reply))
        s.answer(reply)
    # ...typed at the prompt.
    task = copy_task(learned["fruit"], tmp_path)
    scene = SAMPLES / "fruit" / "scenes" / "crates_shuffled.json"

    result = lira(
        "query",
        task,
        "--scene",
        scene,
        "--feedback",
        mode,
        "--no-map",
        stdin="\n".join(lines) + "\n",
    )

    assert result.exit_code == 0, result.stderr
    assert f"{questions} questions; wrote {task}" in result.stderr
    assert result.stdout.count("is this the goal?") == questions
    assert "top view" not in result.stdout
    plan_frames = [p.frames for p in s.plan]
    assert [
        c["frames"]
        for seg in load(task)["segments"]
        for c in seg["candidates"]
        if c["status"] == "valid"
    ] == [f for frames in plan_frames for f in frames]


@pytest.mark.parametrize(("mode", "questions"), [("label", 8), ("push", 4), ("move", 2)])
def test_a_program_speaks_the_jsonl_protocol(
    learned: dict[str, Path], tmp_path: Path, mode: str, questions: int
) -> None:
    import subprocess
    import sys

    # The program knows the right goal of each segment (it watched the teacher).
    s = session(learned["fruit"], "fruit", "crates_shuffled", "move")
    teacher.run(s, truth("fruit"), "move")
    goals = {p.index: np.array(p.goal.position) for p in s.plan}
    task = copy_task(learned["fruit"], tmp_path)
    scene = SAMPLES / "fruit" / "scenes" / "crates_shuffled.json"
    command = [
        sys.executable,
        "-m",
        "lira_cli",
        "query",
        str(task),
        "--scene",
        str(scene),
        "--protocol",
        "jsonl",
        "--feedback",
        mode,
    ]

    with subprocess.Popen(
        command, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    ) as proc:
        assert proc.stdin is not None
        assert proc.stdout is not None
        events = []
        for line in proc.stdout:
            event = json.loads(line)  # every stdout line is one JSON object
            events.append(event)
            if event["event"] != "ask":
                continue
            right = truth("fruit")[event["segment"]]
            goal = goals[event["segment"]]
            if right in event["group"]:
                reply: dict[str, Any] = {"answer": "yes"}
            elif mode == "label":
                reply = {"answer": "no"}
            elif mode == "push":
                reply = {
                    "answer": "push",
                    "direction": (goal - np.array(event["goal"]["position"])).tolist(),
                }
            else:
                reply = {"answer": "move", "position": goal.tolist()}
            proc.stdin.write(json.dumps(reply) + "\n")
            proc.stdin.flush()
        proc.stdin.close()
        assert proc.wait() == 0, proc.stderr.read() if proc.stderr else ""

    assert sum(e["event"] == "ask" for e in events) == questions
    assert events[-1] == {"event": "done", "questions": questions, "written": str(task)}
    resolved = {e["segment"]: e["group"] for e in events if e["event"] == "resolved"}
    assert all(truth("fruit")[k] in group for k, group in resolved.items())


def test_outputs_are_checked_before_any_question(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    task = copy_task(learned["boxes"], tmp_path)
    before = task.read_bytes()
    scene = SAMPLES / "boxes" / "scenes" / "stack_broken.json"

    for flags, fragment in (
        (["--plan", tmp_path / "missing" / "plan.json"], "does not exist"),
        (["--plan", task], "would overwrite the input"),
        (["--out", tmp_path / "missing" / "out.json"], "does not exist"),
        (["--grouping-distance", "nan"], "finite"),
        (["--move-tolerance", "nan"], "finite"),
    ):
        result, events = jsonl(lira, [task, "--scene", scene, *flags], [{"answer": "no"}])
        assert result.exit_code == 2, result.stderr
        assert fragment in result.stderr
        assert events == []
        assert task.read_bytes() == before


def test_notes_of_the_session_reach_stderr(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    task = copy_task(learned["fruit"], tmp_path)
    scene = SAMPLES / "fruit" / "scenes" / "crates_shuffled.json"

    result, _ = jsonl(lira, [task, "--scene", scene, "--dry-run"], [{"answer": "skip"}] * 2)

    assert result.exit_code == 0, result.stderr
    assert "where cucumber was put is unknown" in result.stderr
    assert all(line.startswith("{") for line in result.stdout.splitlines())


def test_a_huge_push_is_only_a_direction(learned: dict[str, Path]) -> None:
    s = broken(learned, "push")
    orange = np.array(teacher.true_goal(s, ["box_orange"]))
    towards = orange - np.array(s.pending.goal.position)
    huge = tuple(float(v) for v in towards / np.abs(towards).max() * 1e308)

    events = s.answer(Answer(kind="push", direction=huge))

    assert isinstance(events[0], Resolved)
    assert events[0].group == [["box_orange"]]


def test_a_base_pose_in_a_scene_is_ignored_with_a_note(
    learned: dict[str, Path], tmp_path: Path
) -> None:
    data = json.loads((SAMPLES / "boxes" / "scenes" / "stack_broken.json").read_text())
    data["frames"]["panda_link0"] = {"position": [1.0, 0.0, 0.0], "orientation": [0, 0, 0, 1]}
    scene = tmp_path / "scene.json"
    scene.write_text(json.dumps(data))

    s = Session(load_model(learned["boxes"]), load_scene(scene, RoleSpec()))

    assert any("base frame panda_link0 is ignored" in n for n in s.notes)


def test_the_map_numbers_the_other_groups_from_one(learned: dict[str, Path]) -> None:
    from lira_cli.cli.frontends import render_map

    s = broken(learned)
    drawing = "\n".join(render_map(s))

    assert "*" in drawing
    assert "1" in drawing.split("top view")[0]
    assert "2" not in drawing.split("top view")[0]
    assert "in the gripper: box_black" in drawing


def test_a_stacked_pair_takes_the_base_x_not_sensor_noise(lira: Lira, tmp_path: Path) -> None:
    task = tmp_path / "pairs.json"
    boxes = SAMPLES / "boxes"
    assert (
        lira("learn", boxes / "demo1.bag", boxes / "demo2.bag", "--pairs", "-o", task).exit_code
        == 0
    )
    pair = next(
        c
        for c in load(task)["segments"][1]["candidates"]
        if c["frames"] == ["box_green", "box_orange"]
    )
    assert pair["status"] == "valid"
    # The stack turned 0.5 rad between the demonstrations; a frame that only
    # knows the boxes' positions cannot follow that turn, so the spread is half
    # of it, and not whatever the millimetres of mocap noise would make it.
    assert pair["rotation_spread"] == pytest.approx(0.25, abs=0.02)

    s = Session(load_model(task), load_scene(boxes / "scenes" / "stack_moved.json", RoleSpec()))

    assert teacher.run(s, truth("boxes"), "label") == 0


def test_a_dead_end_mid_query_still_reports_what_was_resolved(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    task = copy_task(learned["fruit"], tmp_path)
    data = load(task)
    for c in data["segments"][3]["candidates"]:
        if c["frames"] != ["cucumber"]:
            c.update(status="eliminated", reason="feedback")
    task.write_text(json.dumps(data))
    before = task.read_bytes()
    scene = SAMPLES / "fruit" / "scenes" / "crates_shuffled.json"

    result, events = jsonl(lira, [task, "--scene", scene], [{"answer": "skip"}])

    assert result.exit_code == 1
    assert "segment 4" in result.stderr
    assert [e["event"] for e in events][-3:] == ["resolved", "resolved", "done"]
    assert events[-1] == {"event": "done", "questions": 1, "written": None}
    assert task.read_bytes() == before


def test_goals_have_one_sign_and_no_negative_zeros(learned: dict[str, Path]) -> None:
    from lira_cli.geometry.transforms import mean_quaternion

    assert mean_quaternion([[-1.0, 0.0, 0.0, 0.0]]).tolist() == [1.0, 0.0, 0.0, 0.0]
    s = session(learned["boxes"], "boxes", "stack_moved")
    s.start()
    for step in s.plan:
        q = step.goal.orientation
        assert not any(str(v) == "-0.0" for v in q)
        first = next(v for v in (q[3], q[0], q[1], q[2]) if abs(v) > 1e-12)
        assert first > 0
