"""Bad input: one clear line on stderr, the right exit code, no traceback, nothing half-written."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.support import Lira, assert_clean_failure, load, one_box_demo


def test_a_failed_learn_leaves_an_existing_task_untouched(lira: Lira, tmp_path: Path) -> None:
    demo = one_box_demo(tmp_path / "d.bag")
    task = tmp_path / "task.json"
    assert lira("learn", demo, "-o", task).exit_code == 0
    before = task.read_bytes()
    (tmp_path / "bad.bag").write_text("nope")

    result = lira("learn", tmp_path / "bad.bag", "-o", task, "--force")

    assert result.exit_code == 1
    assert task.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.bag", "d.bag", "task.json"]


def test_learning_anew_over_feedback_needs_force(lira: Lira, tmp_path: Path) -> None:
    demo = one_box_demo(tmp_path / "d.bag")
    task = tmp_path / "task.json"
    assert lira("learn", demo, "-o", task).exit_code == 0
    data = load(task)
    data["history"] = [
        {
            "timestamp": "2026-12-13T00:00:00+00:00",
            "scene": "s.json",
            "segment": 2,
            "feedback": "label",
            "proposed": [["panda_link0"]],
            "answer": {"kind": "no"},
            "eliminated": [["panda_link0"]],
        }
    ]
    task.write_text(json.dumps(data))

    assert_clean_failure(
        lira("learn", demo, "-o", task), 2, "1 answers of the teacher", "--into", "--force"
    )
    assert lira("learn", demo, "-o", task, "--force").exit_code == 0


def test_usage_errors(lira: Lira, tmp_path: Path) -> None:
    demo = one_box_demo(tmp_path / "d.bag")

    assert_clean_failure(lira("learn", demo, "--bogus"), 2, "--bogus")
    assert_clean_failure(
        lira("learn", demo, "--closed-below", "0.05"),
        2,
        "--closed-below and --open-above go together",
    )
    assert_clean_failure(
        lira("learn", demo, "--closed-below", "0.07", "--open-above", "0.05"),
        2,
        "must not be below",
    )
    assert_clean_failure(lira("learn", demo, "--max-gap", "0"), 2, "--max-gap")
    task = tmp_path / "task.json"
    assert lira("learn", demo, "-o", task).exit_code == 0
    assert_clean_failure(
        lira("learn", "--into", task, demo, "--min-dwell", "0.5"), 2, "--min-dwell", "learn anew"
    )


def test_traceback_flag_shows_the_stack(lira: Lira, chdir_tmp: Path) -> None:
    (chdir_tmp / "notes.bag").write_text("nope")

    result = lira("learn", "notes.bag", "--traceback")

    assert result.exit_code == 1
    assert "Traceback" in result.stderr
    assert "lira: error: notes.bag: not a recording" in result.stderr


def test_the_installed_command_and_python_m(tmp_path: Path) -> None:
    demo = one_box_demo(tmp_path / "d.mcap", "ros2_tf", "mcap", seed=0)
    script = Path(sys.executable).with_name("lira")
    assert script.exists(), "the lira console script is not installed next to this Python"
    env = dict(os.environ, COLUMNS="120")

    learned = subprocess.run(
        [str(script), "learn", str(demo), "-o", str(tmp_path / "t.json")],
        capture_output=True,
        text=True,
        env=env,
        check=False,
    )
    assert learned.returncode == 0, learned.stderr
    assert load(tmp_path / "t.json")["segments"][0]["action_at_end"] == "grasp"

    missing = subprocess.run(
        [str(script), "inspect", str(tmp_path / "none.json")],
        capture_output=True,
        text=True,
        env=env,
        check=False,
    )
    assert missing.returncode == 2
    assert missing.stderr.startswith("lira: error: ")
    assert "Traceback" not in missing.stderr

    module = subprocess.run(
        [sys.executable, "-m", "lira_cli", "inspect", str(tmp_path / "t.json"), "--json"],
        capture_output=True,
        text=True,
        env=env,
        check=False,
    )
    assert module.returncode == 0, module.stderr
    assert json.loads(module.stdout)["segments"][0]["valid"][0]["name"] == "box"


def test_an_output_never_overwrites_an_input_or_a_foreign_file(lira: Lira, tmp_path: Path) -> None:
    demo = one_box_demo(tmp_path / "d.mcap", "ros2_tf", "mcap", seed=0)
    before = demo.read_bytes()
    notes = tmp_path / "notes.txt"
    notes.write_text("mine")

    assert_clean_failure(lira("learn", demo, "-o", demo), 2, "would overwrite the input")
    assert_clean_failure(lira("learn", demo, "-o", demo, "--force"), 2, "would overwrite the input")
    assert_clean_failure(lira("learn", demo, "-o", notes), 2, "is not a lira task file", "--force")
    assert_clean_failure(lira("learn", demo, "-o", tmp_path), 2, "is a directory")
    assert demo.read_bytes() == before
    assert notes.read_text() == "mine"
    assert lira("learn", demo, "-o", notes, "--force").exit_code == 0


@pytest.mark.parametrize(
    "flags",
    [
        ["--max-gap", "nan"],
        ["--manipulation-distance", "nan"],
        ["--variance-tolerance", "inf"],
        ["--min-dwell", "-1"],
    ],
)
def test_flags_must_be_finite_numbers(lira: Lira, chdir_tmp: Path, flags: list[str]) -> None:
    (chdir_tmp / "d.bag").write_text("never read: the flags are checked first")

    assert_clean_failure(lira("learn", "d.bag", *flags), 2, flags[0])
