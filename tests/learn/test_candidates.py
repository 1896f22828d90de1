"""Candidates: each segment's goal expressed in every frame, at the gripper event that ends it."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tests.support import (
    CONVENTIONS,
    Lira,
    learn_task,
    on_top_of,
    one_box_layout,
    pick_place,
    write,
)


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
