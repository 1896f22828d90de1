"""What a newcomer met in their first hour (issue 25), as they see it: whole lines in pipes,
units in help, and a protocol client that knows no rule questions."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from tests.support import SAMPLES, Lira, copy_task, sample_demos


def test_piped_lines_are_whole_and_end_without_padding(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    # The boxes sample warns in a long sentence that wrapped at 80 columns in a pipe.
    shown = lira("inspect", learned["boxes"]).stdout
    [warning] = [line for line in shown.splitlines() if "never separated" in line]
    assert warning.endswith("in the next demonstration")
    roles = [
        line
        for line in lira("topics", *sample_demos("stacking")).stdout.splitlines()
        if line.startswith("roles:")
    ]
    assert roles
    assert all(line.rstrip().endswith(")") for line in roles)  # the last frame's topic, whole
    task = copy_task(learned["boxes"], tmp_path)
    scene = SAMPLES / "boxes" / "scenes" / "stack_broken.json"
    lira("query", task, "--scene", scene, "--no-map", stdin="n\n")
    history = lira("history", task).stdout
    assert history.count("\n") >= 3
    for output in (shown, history):
        assert not [line for line in output.splitlines() if line != line.rstrip()]


def test_help_names_seconds_and_newtons(lira: Lira, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("COLUMNS", "200")
    text = lira("query", "--help").stdout
    for flag in ("--wait", "--motion-timeout", "--event-timeout", "--view-linger",
                 "--push-time", "--move-rest", "--answer-wait"):  # fmt: skip
        assert re.search(rf"{flag}\s+SECONDS", text), flag
    assert re.search(r"--push-force\s+NEWTONS", text)
    assert re.search(r"--no-rules\s", text)
    # At 80 columns a default longer than its column is folded onto the next line, not cut.
    monkeypatch.setenv("COLUMNS", "80")
    narrow = lira("query", "--help").stdout
    assert "…" not in narrow
    help_column = "".join(line[37:-1].strip() for line in narrow.splitlines() if "│" in line)
    assert "/cartesian_impedance_example_controller/equilibrium_pose" in help_column


def test_no_rules_asks_a_client_that_knows_no_rule_event_segment_by_segment(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    task = copy_task(learned["stacking"], tmp_path)
    scene = SAMPLES / "stacking" / "scenes" / "scenario_2.json"
    with_rules = lira(
        "query", task, "--scene", scene, "--protocol", "jsonl", "--dry-run",
        stdin='{"answer": "yes"}\n' * 6,
    )  # fmt: skip
    assert any(json.loads(x)["event"] == "rule" for x in with_rules.stdout.splitlines())
    # A client written before rule questions: a yes to each of the three place questions
    # (the first proposal is right in this scene), and nothing else.
    answers = ['{"answer": "yes"}'] * 3
    result = lira(
        "query", task, "--scene", scene, "--protocol", "jsonl", "--dry-run", "--no-rules",
        stdin="\n".join(answers) + "\n",
    )  # fmt: skip
    assert result.exit_code == 0, result.stderr
    events = [json.loads(x) for x in result.stdout.splitlines()]
    assert "rule" not in {e["event"] for e in events}
    assert events[-1]["event"] == "done"
    assert [e["segment"] for e in events if e["event"] == "ask"] == [2, 4, 6]


def test_a_query_stopped_at_its_first_question_counts_no_answer_and_history_shows_it(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    task = copy_task(learned["boxes"], tmp_path)
    scene = SAMPLES / "boxes" / "scenes" / "stack_broken.json"
    stopped = lira("query", task, "--scene", scene, "--no-map", stdin="quit\n")
    assert stopped.exit_code == 130
    assert f"stopped after 0 answers; wrote {task}: the same query resumes after segment 1" in (
        stopped.stderr
    )
    shown = lira("history", task).stdout.splitlines()
    assert shown == [
        f"{task}: no answers yet",
        f"stopped query of {scene}: 1 segment handled; the same query resumes after segment 1",
    ]


def test_the_wrong_kind_of_file_is_named_as_what_it_is(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    task = copy_task(learned["boxes"], tmp_path)
    scene = SAMPLES / "boxes" / "scenes" / "stack_broken.json"
    plan = tmp_path / "plan.json"
    lira("query", task, "--scene", scene, "--dry-run", "--plan", plan, "--no-map", stdin="y\n")
    assert plan.is_file()
    other = tmp_path / "other.json"
    other.write_bytes(task.read_bytes())
    cases = {
        ("inspect", plan): f"{plan} is a plan (written by lira query --plan), not a lira task (written by lira learn)",
        ("query", task, "--scene", other, "--dry-run"): f"{other} is a lira task (written by lira learn), not a scene (schemas/scene.schema.json)",
        ("inspect", scene): f"{scene} is a scene (schemas/scene.schema.json), not a lira task (written by lira learn)",
    }  # fmt: skip
    for args, said in cases.items():
        result = lira(*args)
        assert result.exit_code == 1, args
        assert result.stderr == f"lira: error: {said}\n"


def test_an_invalid_task_shows_at_most_three_field_errors(lira: Lira, tmp_path: Path) -> None:
    broken = tmp_path / "broken.json"
    broken.write_text(json.dumps({"schema_version": 1, "parameters": {}, "segments": [1, 2, 3, 4]}))
    lines = lira("inspect", broken).stderr.splitlines()
    assert lines[0].startswith(f"lira: error: {broken}: not a valid lira task file (")
    assert len(lines) == 5
    assert lines[-1].startswith("  ... and ")


def test_frames_rigidly_attached_are_named_as_one_not_to_be_moved_apart(
    lira: Lira, tmp_path: Path
) -> None:
    # The camera's two TF frames, fixed to each other on the robot, and two boxes stacked.
    camera = lira("learn", *sample_demos("cucumber_box"), "--pairs", "-o", tmp_path / "c.json")
    assert camera.exit_code == 0, camera.stderr
    [said] = [
        line for line in camera.stderr.splitlines() if "camera_link" in line and "warning" in line
    ]
    assert "camera_color_optical_frame and camera_link are rigidly attached" in said
    assert "move" not in said
    boxes = lira("learn", *sample_demos("boxes"), "-o", tmp_path / "b.json")
    assert "move box_orange away from box_green in the next demonstration" in boxes.stderr
