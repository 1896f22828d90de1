"""Task files: read and validated with one line per bad field, written atomically."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import pytest

from lira_cli.errors import ModelError
from lira_cli.model import write_atomic
from tests.support import Lira, assert_clean_failure, load, one_answer, one_box_demo


def test_an_invalid_task_file_lists_errors_field_by_field(lira: Lira, tmp_path: Path) -> None:
    demo = one_box_demo(tmp_path / "d.bag")
    task = tmp_path / "task.json"
    assert lira("learn", demo, "-o", task).exit_code == 0
    data = load(task)
    data["segments"][0]["candidates"][0]["status"] = "maybe"
    data["segments"][1]["duration"] = "long"
    task.write_text(json.dumps(data))

    stderr = assert_clean_failure(lira("inspect", task), 1, str(task), "2 errors")

    assert "segments[0].candidates[0].status" in stderr
    assert "segments[1].duration" in stderr


def test_a_task_file_from_a_newer_lira(lira: Lira, tmp_path: Path) -> None:
    task = tmp_path / "task.json"
    task.write_text(json.dumps({"schema_version": 7}))

    assert_clean_failure(lira("inspect", task), 1, "newer lira", "schema_version 7", "upgrade")


def test_a_task_file_that_is_not_json(lira: Lira, tmp_path: Path) -> None:
    task = tmp_path / "task.json"
    task.write_text("{not json")

    assert_clean_failure(lira("inspect", task), 1, "not valid JSON")
    demo = tmp_path / "x.bag"
    demo.write_bytes(b"#ROSBAG V2.0\n")
    assert_clean_failure(lira("learn", "--into", task, demo), 1, "not valid JSON")


def _rule_entry(number: int, segments: list[int], frame: str = "box") -> dict[str, Any]:
    """A confirmed rule as a task file stores it."""
    goal = {"position": [0.5, 0.0, 0.1], "orientation": [0.0, 0.0, 0.0, 1.0]}
    rule = {
        "id": number,
        "relation": "released-on",
        "description": "the goal on the object each released object was put on",
        "segments": [{"segment": k, "frames": [frame], "goal": goal} for k in segments],
    }
    return one_answer(segment=segments[0], answer={"kind": "yes"}, eliminated=[], rule=rule)


@pytest.mark.parametrize(
    ("edit", "fragment"),
    [
        (
            lambda t: t["segments"][1]["candidates"][0]["relative_goal"].update(
                orientation=[0, 0, 0, 0]
            ),
            "not all zeros",
        ),
        (
            lambda t: t["segments"][1]["candidates"][0].update(status="valid", reason="variance"),
            "a valid candidate has no reason",
        ),
        (lambda t: t["segments"][1].update(index=7), "segments[1].index is 7"),
        (
            lambda t: t["segments"][0]["candidates"][0].update(frames=["box", "box"]),
            "two different frames",
        ),
        (lambda t: t["segments"][0]["candidates"][0].update(frames=["shelf"]), "not in frames"),
        (lambda t: t.update(frames=[]), "must start with the base frame"),
        (
            lambda t: t["segments"][0]["candidates"][0].update(variance=-0.001),
            "segments[0].candidates[0].variance: Input should be greater than or equal to 0",
        ),
        (
            lambda t: t["segments"][0]["candidates"][0].update(rotation_spread=-1.0),
            "segments[0].candidates[0].rotation_spread",
        ),
        (lambda t: t["segments"][1].update(index=1), "segments[1].index is 1"),
        (lambda t: t.update(segments=[]), "segments: List should have at least 1 item"),
        (
            lambda t: t["demonstrations"][0]["segments"][1].update(index=1),
            "demonstrations[0]: Value error, segments[1].index is 1, but it is segment 2",
        ),
        (
            lambda t: t["segments"][1]["candidates"][0]["relative_goal"].update(
                position=[1e308, 0, 0]
            ),
            "segments[1].candidates[0]: Value error, the relative goal lies 1e+308 m",
        ),
        (
            lambda t: t.update(history=[one_answer(segment=99, eliminated=[])]),
            "history[0] answers segment 99, but the task has 2",
        ),
        (
            lambda t: t.update(history=[one_answer(answer={"kind": "yes"}, by_rule=99)]),
            "history[0].by_rule is 99, but no rule of that number was confirmed before it",
        ),
        (
            lambda t: t.update(history=[_rule_entry(1, [1, 2]), _rule_entry(1, [1, 2])]),
            "history[1].rule.id 1 is the number of an earlier rule",
        ),
        (
            lambda t: t.update(history=[_rule_entry(1, [2, 2])]),
            "history[0].rule names segment [2, 2] more than once",
        ),
        (
            lambda t: t.update(history=[_rule_entry(1, [1, 2], frame="nope")]),
            "history[0].rule names ['nope'], which are not in frames",
        ),
    ],
)
def test_a_task_file_must_be_consistent(
    lira: Lira, tmp_path: Path, edit: Any, fragment: str
) -> None:
    demo = one_box_demo(tmp_path / "d.bag")
    task = tmp_path / "task.json"
    assert lira("learn", demo, "-o", task).exit_code == 0
    data = load(task)
    edit(data)
    task.write_text(json.dumps(data))

    assert_clean_failure(lira("inspect", task), 1, fragment)


def test_a_task_file_with_nan_is_refused(lira: Lira, tmp_path: Path) -> None:
    demo = one_box_demo(tmp_path / "d.bag")
    task = tmp_path / "task.json"
    assert lira("learn", demo, "-o", task).exit_code == 0
    task.write_text(task.read_text().replace('"variance": null', '"variance": NaN', 1))

    assert_clean_failure(lira("inspect", task), 1, "finite")


def test_a_directory_given_as_a_task_file_is_a_usage_error(lira: Lira, tmp_path: Path) -> None:
    assert_clean_failure(lira("inspect", tmp_path), 2, "is a directory")


def test_a_failed_write_leaves_the_old_file_and_no_temporary(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    target = tmp_path / "task.json"
    target.write_text("old")

    def disk_full(fd: int) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "fsync", disk_full)
    with pytest.raises(ModelError, match="No space left on device"):
        write_atomic(target, "new")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["task.json"]

    monkeypatch.undo()
    write_atomic(target, "new")
    assert target.read_text() == "new"
    assert [p.name for p in tmp_path.iterdir()] == ["task.json"]
