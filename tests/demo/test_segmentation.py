"""Segments: one per gripper event, and a trailing move of its own when it is large enough."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from lira_cli.geometry.transforms import FloatArray
from lira_cli.sim.motion import OPEN_WIDTH, Timeline, translate
from tests.support import (
    BOX,
    CONVENTIONS,
    Lira,
    learn_task,
    on_top_of,
    one_box_layout,
    one_box_timeline,
    pick_place,
    segment_candidates,
    valid,
    write,
)


def test_a_trailing_move_becomes_a_segment_unless_it_is_too_small(
    tmp_path: Path, lira: Lira
) -> None:
    timeline = one_box_timeline(seed=0, retreat=0.15)
    demo = write(tmp_path / "retreat.bag", CONVENTIONS["franka_ros1"](timeline), "bag")

    task = learn_task(lira, demo, tmp_path).task
    assert [s["action_at_end"] for s in task["segments"]] == ["grasp", "release", "none"]

    task = learn_task(lira, demo, tmp_path, "--min-displacement", "0.2").task
    assert [s["action_at_end"] for s in task["segments"]] == ["grasp", "release"]


# --- Which frames are carried ----------------------------------------------------------


def _closed_span(timeline: Timeline) -> tuple[int, int]:
    """Sample indices of the grasp and of the release (the gripper closed between them)."""
    closed = np.flatnonzero(timeline.width < (OPEN_WIDTH + BOX) / 2)
    return int(closed[0]), int(closed[-1])


def _with_a_moving_neighbour(
    moved: Callable[[Timeline, int, int], FloatArray],
) -> Timeline:
    """The box picked and put on the target while ``neighbour`` (10 cm from the box, on
    the table) moves as ``moved(timeline, grasp, release)`` says: a ``(n, 4, 4)`` path."""
    layout = one_box_layout()
    layout["neighbour"] = layout["box"] @ translate((0.0, 0.10, 0.0))
    timeline = pick_place(layout, "box", on_top_of(layout, "target"), seed=3)
    grasp, release = _closed_span(timeline)
    timeline.objects["neighbour"] = moved(timeline, grasp, release)
    return timeline


def _pushed(timeline: Timeline, grasp: int, release: int) -> FloatArray:
    # Pushed along the table by the carried box: it covers 80 % of the gripper's way across
    # the table and none of its lift, so it moves 25 cm and drifts up to 19 cm from its
    # place relative to the gripper.
    poses: FloatArray = timeline.objects["neighbour"].copy()
    way = timeline.ee2base[:, :2, 3] - timeline.ee2base[grasp, :2, 3]
    poses[grasp:release, :2, 3] += 0.8 * way[grasp:release]
    poses[release:, :2, 3] = poses[release - 1, :2, 3]
    return poses


def _by_hand(timeline: Timeline, grasp: int, release: int) -> FloatArray:
    # Someone's hand carries it along beside the gripper, lagging by up to 6 cm.
    poses: FloatArray = timeline.objects["neighbour"].copy()
    start = np.linalg.inv(timeline.ee2base[grasp]) @ poses[grasp]
    lag = np.linspace(0.0, 0.06, release - grasp)
    beside = timeline.ee2base[grasp:release] @ start
    beside[:, 0, 3] -= lag
    poses[grasp:release] = beside
    poses[release:] = poses[release - 1]
    return poses


@pytest.mark.parametrize("moved", [_pushed, _by_hand], ids=["pushed", "by-hand"])
def test_a_frame_that_moves_while_the_gripper_is_closed_is_not_carried_unless_it_keeps_its_place(
    tmp_path: Path, lira: Lira, moved: Callable[[Timeline, int, int], FloatArray]
) -> None:
    timeline = _with_a_moving_neighbour(moved)
    grasp, release = _closed_span(timeline)
    path = timeline.objects["neighbour"][grasp:release, :3, 3]
    assert np.linalg.norm(path[-1] - path[0]) > 0.05  # it did move, far more than 2 cm
    demo = write(tmp_path / "demo.bag", CONVENTIONS["franka_ros1"](timeline), "bag")

    task = learn_task(lira, demo, tmp_path).task

    assert task["demonstrations"][0]["segments"][1]["manipulated"] == ["box"]
    place = segment_candidates(task, 2)
    assert place["box"] == ("eliminated", "manipulated")
    assert place["neighbour"] == ("valid", None)
    assert "neighbour" in valid(task, 2)
