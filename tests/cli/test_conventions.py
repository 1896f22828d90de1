"""What every command does alike: one error line on stderr, exit code 2 for usage, --traceback."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.support import Lira, assert_clean_failure, load, one_box_demo


def test_impossible_flags_are_usage_errors_naming_the_flag(lira: Lira, tmp_path: Path) -> None:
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


def test_the_installed_command_and_python_m_lira_cli_behave_alike(tmp_path: Path) -> None:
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


COMMANDS = ["learn", "topics", "inspect", "query", "view", "plot", "simulate", "history"]


@pytest.mark.parametrize("command", ["", *COMMANDS])
def test_dash_h_is_help_and_help_names_values_with_words(lira: Lira, command: str) -> None:
    args = [command] if command else []

    short = lira(*args, "-h")
    long = lira(*args, "--help")

    assert short.exit_code == 0, short.stderr
    assert short.stdout == long.stdout
    for python_type in ("<list[", "<bool>", "<path>", "<float>", "<int>", "<str>"):
        assert python_type not in short.stdout, python_type


def test_learn_names_its_demonstrations_and_query_marks_the_scene_required(lira: Lira) -> None:
    learn = lira("learn", "-h").stdout
    query = lira("query", "-h").stdout

    assert "DEMO" in learn
    assert "--scene" in query
    scene_line = next(line for line in query.splitlines() if "--scene" in line)
    assert "*" in scene_line.split("--scene")[0]
    assert "[required]" in query


def test_shell_completion_is_offered(lira: Lira, monkeypatch: pytest.MonkeyPatch) -> None:
    assert "--install-completion" in lira("--help").stdout

    # typer names the shell from the parent process (shellingham); under nohup or a CI
    # runner there is none to find and it says "Shell  not supported". Its test switch
    # takes the shell as the option's value instead.
    monkeypatch.setenv("_TYPER_COMPLETE_TEST_DISABLE_SHELL_DETECTION", "1")
    script = lira("--show-completion", "bash")

    assert script.exit_code == 0
    assert "complete" in script.stdout
