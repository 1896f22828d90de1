"""Segments: one per gripper event, and a trailing move of its own when it is large enough."""

from __future__ import annotations

from pathlib import Path

from tests.support import CONVENTIONS, Lira, learn_task, one_box_timeline, write


def test_a_trailing_move_becomes_a_segment_unless_it_is_too_small(
    tmp_path: Path, lira: Lira
) -> None:
    timeline = one_box_timeline(seed=0, retreat=0.15)
    demo = write(tmp_path / "retreat.bag", CONVENTIONS["franka_ros1"](timeline), "bag")

    task = learn_task(lira, demo, tmp_path).task
    assert [s["action_at_end"] for s in task["segments"]] == ["grasp", "release", "none"]

    task = learn_task(lira, demo, tmp_path, "--min-displacement", "0.2").task
    assert [s["action_at_end"] for s in task["segments"]] == ["grasp", "release"]
