"""``lira query``: the text prompt, the JSONL protocol, --dry-run/--out/--plan, and the map."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from lira_cli.cli.prompt import render_map
from lira_cli.model import Answer, Feedback
from tests.query import teacher
from tests.support import SAMPLES, Lira, copy_task, goal_position, load, query_jsonl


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
    assert "it depends on: box_orange" in out
    assert "why: proposed first: its goal is 3 cm from box_orange's origin" in out
    assert "1 other group of candidates remains" in out
    assert "top view" in out
    assert "unknown answer 'what'" in out
    assert "push DX DY DZ" in out  # the help
    assert "segment 2: resolved after asking" in out
    assert "1 question; wrote" in result.stderr
    assert [
        c["frames"] for c in load(task)["segments"][1]["candidates"] if c["status"] == "valid"
    ] == [["box_green"]]
    plan = load(tmp_path / "plan.json")
    assert [s["status"] for s in plan["segments"]] == ["resolved", "resolved"]
    assert plan["segments"][1]["frames"] == [["box_green"]]
    assert plan["segments"][1]["asked"] is True
    inspect = lira("inspect", task)
    assert "history" in inspect.stdout
    assert "box_orange" in inspect.stdout


def test_end_of_input_keeps_what_was_resolved_and_the_same_query_resumes(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    task = copy_task(learned["boxes"], tmp_path)
    scene = SAMPLES / "boxes" / "scenes" / "stack_broken.json"

    for text, said in (
        ("", f"wrote {task}: the same query resumes after segment 1"),
        ("quit\n", "nothing written"),  # it had nothing new to keep
    ):
        result = lira("query", task, "--scene", scene, "--plan", tmp_path / "plan.json", stdin=text)
        assert result.exit_code == 130
        assert said in result.stderr
        progress = load(task)["progress"]
        assert [(p["scene"], len(p["segments"])) for p in progress] == [(str(scene), 1)]
        assert not (tmp_path / "plan.json").exists()

    resumed = lira("query", task, "--scene", scene, stdin="y\n")

    assert resumed.exit_code == 0, resumed.stderr
    assert resumed.stdout.count("is this the goal?") == 1
    assert "segment 1: resolved" in resumed.stdout
    assert "1 question; wrote" in resumed.stderr
    assert load(task)["progress"] == []


def test_a_dry_run_that_stops_writes_nothing(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    task = copy_task(learned["boxes"], tmp_path)
    before = task.read_bytes()
    scene = SAMPLES / "boxes" / "scenes" / "stack_broken.json"

    result = lira("query", task, "--scene", scene, "--dry-run", stdin="quit\n")

    assert result.exit_code == 130
    assert "stopped after 0 answers; nothing written" in result.stderr
    assert task.read_bytes() == before


def test_jsonl_protocol_lines_are_spelled_as_documented(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    task = copy_task(learned["boxes"], tmp_path)
    scene = SAMPLES / "boxes" / "scenes" / "stack_broken.json"

    result, events = query_jsonl(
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
    assert set(ask) == {
        "event",
        "segment",
        "action",
        "goal",
        "group",
        "groups_left",
        "feedback",
        "reason",
    }
    assert (ask["segment"], ask["action"], ask["group"], ask["groups_left"], ask["feedback"]) == (
        2,
        "release",
        [["box_orange"]],
        2,
        "label",
    )
    assert ask["reason"] == "proposed first: its goal is 3 cm from box_orange's origin"
    assert set(ask["goal"]) == {"position", "orientation"}
    assert events[3] == ask  # the same question again
    assert "not valid JSON" in events[2]["message"]
    assert events[6] == {
        "event": "resolved",
        "segment": 2,
        "group": [["box_green"]],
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

    result, events = query_jsonl(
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


def test_dry_run_writes_nothing_and_out_writes_elsewhere(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    task = copy_task(learned["boxes"], tmp_path)
    before = task.read_bytes()
    scene = SAMPLES / "boxes" / "scenes" / "stack_broken.json"

    result, events = query_jsonl(lira, [task, "--scene", scene, "--dry-run"], [{"answer": "no"}])
    assert result.exit_code == 0
    assert events[-1]["written"] is None
    assert task.read_bytes() == before

    other = tmp_path / "other.json"
    result, events = query_jsonl(lira, [task, "--scene", scene, "--out", other], [{"answer": "no"}])
    assert events[-1]["written"] == str(other)
    assert task.read_bytes() == before
    assert len(load(other)["history"]) == 1


def test_a_bad_task_scene_or_flag_is_refused_with_its_exit_code(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    task = copy_task(learned["boxes"], tmp_path)
    scene = SAMPLES / "boxes" / "scenes" / "stack_broken.json"
    (tmp_path / "notatask.json").write_text(json.dumps({"hello": 1}))

    assert lira("query", task).exit_code == 2
    assert "Missing option '--scene'" in lira("query", task).stderr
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


#: A teacher who means the robot base in segment 2 of the fruit task: proposed last.
MEANT = {**teacher.truth("fruit"), 2: ["fr3_link0"]}


@pytest.mark.parametrize(("mode", "questions"), [("label", 6), ("push", 3), ("move", 2)])
def test_the_text_prompt_asks_as_many_questions_as_the_session(
    lira: Lira, learned: dict[str, Path], tmp_path: Path, mode: Feedback, questions: int
) -> None:
    # The truthful teacher's answers, worked out on the session itself...
    s = teacher.sample_session(learned["fruit"], "fruit", "crates_shuffled", mode)
    s.start()
    lines = []
    while s.pending is not None:
        reply = teacher.answer(s, s.pending, MEANT, mode)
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
    assert [
        c["frames"]
        for seg in load(task)["segments"]
        for c in seg["candidates"]
        if c["status"] == "valid"
    ] == [c.frames for seg in s.model.segments for c in seg.valid()]


@pytest.mark.parametrize(("mode", "questions"), [("label", 6), ("push", 3), ("move", 2)])
def test_a_program_speaks_the_jsonl_protocol(
    learned: dict[str, Path], tmp_path: Path, mode: str, questions: int
) -> None:
    # The program knows the right goal of each segment (it watched the teacher).
    s = teacher.sample_session(learned["fruit"], "fruit", "crates_shuffled", "move")
    teacher.run(s, MEANT, "move")
    goals = {p.index: goal_position(p.goal) for p in s.plan}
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
            right = MEANT[event["segment"]]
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
    assert all(MEANT[k] in group for k, group in resolved.items())


def test_notes_of_the_session_reach_stderr(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    task = copy_task(learned["fruit"], tmp_path)
    scene = SAMPLES / "fruit" / "scenes" / "crates_shuffled.json"

    result, _ = query_jsonl(lira, [task, "--scene", scene, "--dry-run"], [{"answer": "skip"}] * 2)

    assert result.exit_code == 0, result.stderr
    assert "where cucumber was put is unknown" in result.stderr
    assert all(line.startswith("{") for line in result.stdout.splitlines())


def test_the_map_numbers_the_other_groups_from_one(learned: dict[str, Path]) -> None:
    s = teacher.broken_stack(learned)
    drawing = "\n".join(render_map(s))

    assert "*" in drawing
    assert "1" in drawing.split("top view")[0]
    assert "2" not in drawing.split("top view")[0]
    assert "in the gripper: box_black" in drawing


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

    result, events = query_jsonl(lira, [task, "--scene", scene], [{"answer": "skip"}])

    assert result.exit_code == 1
    assert "segment 4" in result.stderr
    assert [e["event"] for e in events][-4:] == ["resolved", "resolved", "error", "done"]
    assert events[-1] == {"event": "done", "questions": 1, "written": None}
    assert task.read_bytes() == before


def _events(stdout: str) -> list[dict[str, Any]]:
    return [json.loads(line) for line in stdout.splitlines() if line.strip()]


def test_jsonl_reports_an_error_on_stdout_before_done(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    task = copy_task(learned["boxes"], tmp_path)
    # Only the black box: the place segment has no candidate left in this scene.
    scene = tmp_path / "black_only.json"
    scene.write_text(
        json.dumps(
            {
                "base_frame": "panda_link0",
                "frames": {
                    "box_black": {"position": [0.4, -0.22, 0.05], "orientation": [0, 0, 0, 1]}
                },
            }
        )
    )

    during = lira("query", task, "--scene", scene, "--protocol", "jsonl", "--dry-run")
    before = lira("query", task, "--scene", tmp_path / "missing.json", "--protocol", "jsonl")

    for result in (during, before):
        assert result.exit_code != 0
        events = _events(result.stdout)
        assert [e["event"] for e in events[-2:]] == ["error", "done"]
        assert events[-2]["message"] in result.stderr
        assert result.stderr.count("lira: error:") == 1
    assert "segment 2" in _events(during.stdout)[-2]["message"]
    assert "missing.json" in _events(before.stdout)[-2]["message"]


def test_the_jsonl_protocol_asks_one_rule_for_the_three_boxes(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    task = copy_task(learned["stacking"], tmp_path)
    scene = SAMPLES / "stacking" / "scenes" / "scenario_2.json"

    result, events = query_jsonl(
        lira, [task, "--scene", scene], [{"answer": "maybe"}, {"answer": "yes"}]
    )

    assert result.exit_code == 0, result.stderr
    kinds = [e["event"] for e in events]
    assert kinds == ["resolved", "rule", "invalid", "rule", *["resolved"] * 5, "done"]
    rule = events[1]
    assert events[3] == rule  # the same question again after an answer it could not use
    assert set(rule) == {
        "event",
        "segments",
        "relation",
        "description",
        "frames",
        "goals",
        "groups",
        "question",
        "feedback",
        "reason",
    }
    assert rule["segments"] == [2, 4, 6]
    assert rule["frames"] == [["box_2"], ["box_4"], ["box_6"]]
    assert rule["relation"] == "released-on"
    assert rule["question"].endswith("box_2, box_4, box_6. Is that right for all three?")
    resolved = {e["segment"]: e for e in events if e["event"] == "resolved"}
    for segment, goal in zip(rule["segments"], rule["goals"], strict=True):
        assert resolved[segment]["goal"] == goal
        assert resolved[segment]["rule"] == 1
    assert "rule" not in resolved[1]
    assert events[-1] == {"event": "done", "questions": 1, "written": str(task)}
    listing = lira("history", task)
    assert "rule released-on: box_2, box_4, box_6" in listing.stdout
    assert "(rule confirmed)" in listing.stdout
    shown = lira("inspect", task)
    assert "rule 1 (released-on), confirmed" in shown.stdout
    assert json.loads(lira("inspect", task, "--json").stdout)["rules"][0]["confirmed"] is True
    undone = lira("history", task, "--undo", "2")
    assert undone.exit_code == 0, undone.stderr
    assert ": answers 1, 2, 3, 4)" in undone.stderr
    assert load(task)["history"] == []


def test_the_text_prompt_shows_a_rule_and_why_it_is_asked(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    task = copy_task(learned["stacking"], tmp_path)
    scene = SAMPLES / "stacking" / "scenes" / "scenario_2.json"

    result = lira("query", task, "--scene", scene, "--no-map", "--dry-run", stdin="n\ny\ny\ny\n")

    assert result.exit_code == 0, result.stderr
    out = result.stdout
    assert "segments 2, 4 and 6: the goal on the object each released object was put on" in out
    assert "why: one yes settles 3 segments" in out
    assert out.count("is this the goal?") == 3  # the no: each segment asked
    assert "4 questions" in result.stderr
