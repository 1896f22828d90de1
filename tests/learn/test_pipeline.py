"""The learning pipeline: recordings in every container to a task, and learning more into one (--into)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from lira_cli.sim import Container
from lira_cli.sim.conventions import franka_ros1
from lira_cli.sim.motion import Demonstrator
from lira_cli.sim.tasks import HOME, grasp_in
from tests.support import (
    SAMPLES,
    START,
    Lira,
    assert_clean_failure,
    load,
    one_box_demo,
    one_box_layout,
    segment_candidates,
    three_demos,
    valid,
    write,
)

# Every convention in every container it is recorded in by real setups.
MATRIX: list[tuple[str, Container, str]] = [
    ("franka_ros1", "bag", ".bag"),
    ("franka_ros1", "bag-lz4", ".bag"),
    ("franka_ros1", "bag-bz2", ".bag"),
    ("franka_ros1", "mcap-ros1", ".mcap"),
    ("ros2_tf", "mcap", ".mcap"),
    ("ros2_tf", "mcap-json", ".mcap"),
    ("ros2_tf", "rosbag2", ""),
    ("ros2_tf", "rosbag2-mcap", ""),
    ("ros2_tf", "rosbag2-zstd", ""),
    ("ros2_mocap", "rosbag2", ""),
    ("ros2_apriltag", "mcap", ".mcap"),
]


@pytest.mark.parametrize(("convention", "container", "suffix"), MATRIX)
def test_one_box_pick_and_place_gives_grasp_then_release(
    tmp_path: Path, lira: Lira, convention: str, container: Container, suffix: str
) -> None:
    demo = one_box_demo(tmp_path / f"demo{suffix}", convention, container)
    out = tmp_path / "task.json"

    result = lira("learn", demo, "-o", out)

    assert result.exit_code == 0, result.stderr
    task = load(out)
    assert [s["action_at_end"] for s in task["segments"]] == ["grasp", "release"]
    assert [s["gripper_closed"] for s in task["segments"]] == [False, True]
    # Segment 1: the manipulation prior keeps only the box that is carried next.
    assert valid(task, 1) == ["box"]
    assert {r for s, r in segment_candidates(task, 1).values() if s == "eliminated"} == {
        "manipulation-prior"
    }
    # Segment 2: the carried box cannot be the goal of the segment that carries it.
    assert segment_candidates(task, 2)["box"] == ("eliminated", "manipulated")
    assert "target" in valid(task, 2)
    assert task["segments"][1]["priors"][0]["frames"] == ["box"]
    assert task["history"] == []
    assert task["schema_version"] == 1


def test_into_adds_demonstrations_and_recomputes_variance(tmp_path: Path, lira: Lira) -> None:
    demos = three_demos(tmp_path)
    out = tmp_path / "task.json"
    assert lira("learn", demos[0], "-o", out).exit_code == 0
    assert valid(load(out), 2) == ["panda_link0", "left", "right", "target"]

    result = lira("learn", "--into", out, demos[1], demos[2])

    assert result.exit_code == 0, result.stderr
    task = load(out)
    assert len(task["demonstrations"]) == 3
    assert valid(task, 2) == ["target"]


def test_into_keeps_eliminations_made_by_feedback(tmp_path: Path, lira: Lira) -> None:
    demos = three_demos(tmp_path)
    out = tmp_path / "task.json"
    assert lira("learn", demos[0], "-o", out).exit_code == 0
    task = load(out)
    # As a query answer would: the teacher ruled out 'left' for segment 2.
    left = next(c for c in task["segments"][1]["candidates"] if c["frames"] == ["left"])
    left.update(status="eliminated", reason="feedback")
    out.write_text(__import__("json").dumps(task))

    assert lira("learn", "--into", out, demos[1]).exit_code == 0

    assert segment_candidates(load(out), 2)["left"] == ("eliminated", "feedback")


def test_the_same_recording_twice_is_an_error_also_through_into(tmp_path: Path, lira: Lira) -> None:
    demo = one_box_demo(tmp_path / "demo.bag")
    copy = tmp_path / "copy.bag"
    copy.write_bytes(demo.read_bytes())
    out = tmp_path / "task.json"

    twice = lira("learn", demo, copy, "-o", out)

    assert_clean_failure(twice, 2, f"{copy} is the same recording as {demo}")
    assert not out.exists()
    assert lira("learn", demo, "-o", out).exit_code == 0
    before = out.read_bytes()
    again = lira("learn", "--into", out, copy)
    assert_clean_failure(again, 2, "already in the task")
    assert out.read_bytes() == before


def test_into_ranks_without_what_the_teacher_ruled_out(tmp_path: Path, lira: Lira) -> None:
    task = tmp_path / "task.json"
    boxes = SAMPLES / "boxes"
    assert (
        lira("learn", boxes / "demo1.bag", "-o", task, "--variance-tolerance", "1e-7").exit_code
        == 0
    )
    data = load(task)
    # The teacher said the stack's goal depends on the orange box, not the green one.
    for c in data["segments"][1]["candidates"]:
        if c["frames"] in (["box_green"], ["panda_link0"]):
            c.update(status="eliminated", reason="feedback")
    task.write_text(__import__("json").dumps(data))

    result = lira("learn", "--into", task, boxes / "demo2.bag")

    assert result.exit_code == 0, result.stderr
    learned = load(task)
    assert learned["parameters"]["variance_tolerance"] == 1e-7  # the task's own, not the default
    assert valid(learned, 2) == ["box_orange"]


def test_into_refuses_a_named_setting_that_differs_even_if_it_is_the_default(
    tmp_path: Path, lira: Lira
) -> None:
    demo = one_box_demo(tmp_path / "demo.bag")
    task = tmp_path / "task.json"
    assert lira("learn", demo, "-o", task, "--manipulation-distance", "0.03").exit_code == 0

    result = lira("learn", "--into", task, demo, "--manipulation-distance", "0.02")

    assert result.exit_code == 2
    assert "--manipulation-distance 0.02 differs from the 0.03" in result.stderr
    other = one_box_demo(tmp_path / "other.bag", seed=2)
    assert lira("learn", "--into", task, other).exit_code == 0
    assert load(task)["parameters"]["manipulation_distance"] == 0.03


def test_demonstrations_that_disagree_show_their_events(lira: Lira, tmp_path: Path) -> None:
    layout = one_box_layout()
    good = one_box_demo(tmp_path / "good.bag")
    teacher = Demonstrator(START, HOME, layout, np.random.default_rng(4))
    teacher.pick("box", grasp_in(0.02), 0.05)
    teacher.hold(1.0)
    partial = write(tmp_path / "partial.bag", franka_ros1(teacher.timeline()), "bag")
    out = tmp_path / "t.json"

    stderr = assert_clean_failure(lira("learn", good, partial, "-o", out), 1, "disagree")

    lines = stderr.splitlines()
    assert any(str(good) in line and "grasp" in line and "release" in line for line in lines)
    assert any(str(partial) in line and "grasp" in line and "release" not in line for line in lines)
    assert not out.exists()


def test_into_with_other_thresholds_says_what_the_task_used(lira: Lira, tmp_path: Path) -> None:
    demo = one_box_demo(tmp_path / "d.bag")
    task = tmp_path / "task.json"
    assert lira("learn", demo, "-o", task).exit_code == 0

    stderr = assert_clean_failure(
        lira("learn", "--into", task, demo, "--closed-below", "0.01", "--open-above", "0.02"),
        2,
        "--closed-below 0.01",
    )
    assert "automatic gripper events" in stderr
    assert "None" not in stderr
