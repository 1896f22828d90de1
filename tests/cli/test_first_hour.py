"""What a new user meets first (issue 15, section 6): each detail that was wrong, as they see it."""

from __future__ import annotations

import itertools
import os
from pathlib import Path

import pytest

from lira_cli import __version__
from lira_cli.parallel import WORKER_BYTES, default_workers
from lira_cli.recording import TopicStats
from tests.support import (
    ROOT,
    SAMPLES,
    Lira,
    assert_clean_failure,
    copy_task,
    one_box_messages,
    sample_demos,
    write,
)

BOX_DRAWING = set("─│┃━┏┓┗┛┡┩╇╈├┤┬┴┼└┘┌┐╭╮╯╰")


@pytest.mark.parametrize("flag", ["--version", "-V"])
def test_version_is_printed_by_both_flags(lira: Lira, flag: str) -> None:
    result = lira(flag)

    assert result.exit_code == 0
    assert result.stdout == f"lira {__version__}\n"


def test_learn_refuses_a_task_and_a_summary_both_on_stdout(lira: Lira, tmp_path: Path) -> None:
    result = lira("learn", *sample_demos("boxes"), "-o", "-", "--json")

    assert_clean_failure(result, 2, "-o -", "--json")
    assert result.stdout == ""


def test_the_prompt_help_says_that_quit_keeps_what_was_resolved(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    task = copy_task(learned["boxes"], tmp_path)
    scene = SAMPLES / "boxes" / "scenes" / "stack_broken.json"

    result = lira("query", task, "--scene", scene, "--no-map", stdin="help\nquit\n")

    quit_line = next(line for line in result.stdout.splitlines() if line.strip().startswith("quit"))
    assert "nothing is written" not in quit_line
    assert "written" in quit_line
    assert "resumes" in quit_line


def test_help_shows_text_in_square_brackets(lira: Lira, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("COLUMNS", "200")

    query = lira("query", "--help").stdout
    learn = lira("learn", "--help").stdout

    assert 'pip install "lira-cli[view]"' in query
    assert "[default: 0.04]" in query  # the default read from QuerySettings
    assert "[default: label]" in query
    assert "[default: 0.02, or the --into task's]" in learn  # from the learning Settings


def test_an_unknown_flag_suggests_only_a_close_one(lira: Lira) -> None:
    far = lira("learn", "x.bag", "--bogus")
    near = lira("learn", "x.bag", "--forse")

    assert_clean_failure(far, 2, "No such option: --bogus")
    assert "--base" not in far.stderr
    assert "--force" in near.stderr


def test_topics_counts_in_words_and_numbers(lira: Lira, tmp_path: Path) -> None:
    path = write(tmp_path / "one.mcap", one_box_messages("ros2_tf"), "mcap")

    text = lira("topics", path).stdout
    data = lira.json("topics", path)["recordings"][0]

    chunks = data["container"]["chunks"]
    assert isinstance(chunks, int)
    assert (f"{chunks} chunk," if chunks == 1 else f"{chunks} chunks,") in text
    assert data["messages"] == sum(t["count"] for t in data["topics"])
    assert f"{data['messages']} messages" in text


def test_topics_gives_no_rate_for_a_burst(lira: Lira, tmp_path: Path) -> None:
    messages = one_box_messages("ros2_tf")
    start = messages[0][2]
    burst = [
        ("/burst", "std_msgs/msg/Float64", start + k * 1_000_000, {"data": 1.0}) for k in range(7)
    ]
    path = write(tmp_path / "burst.mcap", sorted([*messages, *burst], key=lambda m: m[2]), "mcap")

    row = next(
        t for t in lira.json("topics", path)["recordings"][0]["topics"] if t["topic"] == "/burst"
    )

    assert row["count"] == 7
    assert row["rate"] is None
    assert TopicStats("/t", ["std_msgs/Float64"], 7, 0.0, 0.01).rate is None
    assert TopicStats("/t", ["std_msgs/Float64"], 11, 0.0, 1.0).rate == pytest.approx(10.0)


def test_topics_names_a_rosbag2_bag_with_mcap_storage_as_rosbag2(lira: Lira) -> None:
    data = lira.json("topics", SAMPLES / "cucumber_box" / "demo1")["recordings"][0]

    assert data["format"] == "rosbag2 (mcap)"


def test_piped_topics_and_inspect_are_plain_text(lira: Lira, learned: dict[str, Path]) -> None:
    for result in (lira("topics", *sample_demos("cup")), lira("inspect", learned["boxes"])):
        assert result.exit_code == 0, result.stderr
        assert not BOX_DRAWING & set(result.stdout), result.stdout[:400]
        assert "---" in result.stdout  # the tables keep their rules, in ASCII


def test_a_topic_not_used_says_why_in_a_whole_sentence(lira: Lira) -> None:
    data = lira.json("topics", SAMPLES / "boxes" / "demo1.bag", "--ee", "/nowhere")
    reasons = [
        t["use"].get("reason", "")
        for r in data["recordings"]
        for t in r["topics"]
        if t["use"].get("role") == "not used"
    ]

    assert reasons
    assert not any(reason.endswith("no candidate is") for reason in reasons)


def test_small_recordings_are_read_without_worker_processes(tmp_path: Path) -> None:
    small = [*sample_demos("boxes"), *sample_demos("cup")]
    big = tmp_path / "big.bag"
    with big.open("wb") as f:
        f.truncate(WORKER_BYTES)

    assert default_workers(small) == 0  # none: read in this process
    assert default_workers([big, big]) == min(2, os.cpu_count() or 1)
    assert default_workers([big]) == 1  # a worker of its own, reading while lira imports the rest


def test_bench_read_says_when_it_skips_its_ros1_half(tmp_path: Path) -> None:
    import subprocess
    import sys

    result = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "bench_read.py"), "--runs", "1", "--images", "2",
         "--real", str(tmp_path)],
        capture_output=True, text=True, check=True, timeout=300,
    )  # fmt: skip

    assert "ROS1 half skipped" in result.stdout
    assert "RuntimeWarning" not in result.stderr


def test_the_readme_is_a_guide_with_contents_and_no_broken_tables() -> None:
    readme = (ROOT / "README.md").read_text(encoding="utf-8").splitlines()
    headings = [line[3:] for line in readme if line.startswith("## ")]

    assert headings[0] == "Contents"
    wanted = ["Quick start", "Recordings lira reads", "Commands", "The task model", "Conventions"]
    assert [h for h in headings if h in wanted] == wanted  # in a newcomer's order
    contents = readme[readme.index("## Contents") : readme.index("## Quick start")]
    for heading in headings[1:]:
        assert any(f"[{heading}]" in line for line in contents), heading
    development = readme[readme.index("## Development") :]
    development = development[
        : next(i for i, text in enumerate(development[1:], 1) if text.startswith("## "))
    ]
    assert len(development) < 10  # the developer's notes live in DEVELOPING.md
    assert "DEVELOPING.md" in "\n".join(development)
    assert (ROOT / "DEVELOPING.md").is_file()
    for before, line in itertools.pairwise(readme):
        if line.startswith("|") and before.strip() and not before.startswith("|"):
            pytest.fail(f"a table row follows a paragraph and renders as raw pipes: {line[:60]}")


@pytest.mark.parametrize("flag", ["--ee", "--gripper", "--base", "--frame"])
def test_an_empty_role_is_refused_not_ignored(lira: Lira, flag: str) -> None:
    result = lira("learn", *sample_demos("boxes"), flag, "")

    assert_clean_failure(result, 2, f"{flag} is empty")


def test_a_negative_seed_is_a_usage_error(lira: Lira, learned: dict[str, Path]) -> None:
    assert_clean_failure(lira("simulate", learned["boxes"], "--seed", "-1"), 2, "--seed")


def test_every_feedback_mode_has_its_words() -> None:
    from typing import get_args

    from lira_cli.model.answers import ANSWERS
    from lira_cli.model.kinds import Feedback

    assert set(ANSWERS.modes) == set(get_args(Feedback))
