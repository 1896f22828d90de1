"""``lira learn``: from recordings on disk to the segments and candidates a person expects."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from lira_cli.sim import Container
from tests.support import (
    CONVENTIONS,
    SAMPLES,
    START,
    Lira,
    box_layout,
    learn_task,
    load,
    on_top_of,
    one_box_demo,
    one_box_layout,
    pick_place,
    segment_candidates,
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


def test_goals_are_the_end_effector_pose_at_each_event(tmp_path: Path, lira: Lira) -> None:
    layout = one_box_layout()
    place = on_top_of(layout, "target")
    timeline = pick_place(layout, "box", place, seed=3)
    task = learn_task(
        lira, write(tmp_path / "d.mcap", CONVENTIONS["ros2_tf"](timeline), "mcap"), tmp_path
    ).task

    place_goal = next(
        c for c in task["segments"][1]["candidates"] if c["frames"] == ["panda_link0"]
    )
    # Within the teacher's few millimetres of the intended place pose.
    assert np.allclose(place_goal["relative_goal"]["position"], place[:3, 3], atol=0.01)
    target_goal = next(c for c in task["segments"][1]["candidates"] if c["frames"] == ["target"])
    assert np.allclose(target_goal["relative_goal"]["position"], [0.0, 0.0, 0.03], atol=0.01)


def three_demos(tmp_path: Path, container: Container = "bag", suffix: str = ".bag") -> list[Path]:
    rng = np.random.default_rng(7)
    paths = []
    for i in range(3):
        spots = rng.uniform([0.35, -0.3, -0.5], [0.7, 0.3, 0.5], size=(4, 3))
        layout = box_layout(
            box=tuple(spots[0]), target=tuple(spots[1]), left=tuple(spots[2]), right=tuple(spots[3])
        )
        timeline = pick_place(
            layout, "box", on_top_of(layout, "target"), seed=10 + i, start=START + 100 * i
        )
        paths.append(
            write(tmp_path / f"demo{i}{suffix}", CONVENTIONS["franka_ros1"](timeline), container)
        )
    return paths


def test_three_demonstrations_leave_only_the_target_valid_for_the_place(
    tmp_path: Path, lira: Lira
) -> None:
    demos = three_demos(tmp_path)
    out = tmp_path / "task.json"

    result = lira("learn", *demos, "-o", out)

    assert result.exit_code == 0, result.stderr
    task = load(out)
    assert valid(task, 2) == ["target"]
    place = segment_candidates(task, 2)
    assert place["panda_link0"] == ("eliminated", "variance")
    assert place["left"] == ("eliminated", "variance")
    assert place["right"] == ("eliminated", "variance")
    assert place["box"] == ("eliminated", "manipulated")
    target = next(c for c in task["segments"][1]["candidates"] if c["frames"] == ["target"])
    # Three demonstrations placed within a few millimetres: a small variance, not null.
    assert 0 < target["variance"] < 1e-4
    assert target["rotation_spread"] is not None
    assert [d["source"] for d in task["demonstrations"]] == [str(p) for p in demos]
    assert all(len(d["sha256"]) == 64 for d in task["demonstrations"])


def test_variance_is_null_with_one_demonstration(tmp_path: Path, lira: Lira) -> None:
    task = learn_task(lira, one_box_demo(tmp_path / "demo.bag"), tmp_path).task

    for segment in task["segments"]:
        assert all(
            c["variance"] is None and c["rotation_spread"] is None for c in segment["candidates"]
        )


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


def test_the_same_recording_twice_is_a_warning(tmp_path: Path, lira: Lira) -> None:
    demo = one_box_demo(tmp_path / "demo.bag")
    out = tmp_path / "task.json"

    result = lira("learn", demo, demo, "-o", out)

    assert result.exit_code == 0
    assert "is the same recording as" in result.stderr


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
    assert lira("learn", "--into", task, demo).exit_code == 0
    assert load(task)["parameters"]["manipulation_distance"] == 0.03
