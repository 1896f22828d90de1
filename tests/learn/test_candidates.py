"""Candidates: each segment's goal expressed in every frame, at the gripper event that ends it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from lira_cli.demo.roles import RoleSpec
from lira_cli.model import load_model
from lira_cli.query import Session, load_scene
from tests.query import teacher
from tests.support import (
    CONVENTIONS,
    SAMPLES,
    Lira,
    learn_task,
    load,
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


def test_a_stacked_pair_takes_the_base_x_not_sensor_noise(lira: Lira, tmp_path: Path) -> None:
    task = tmp_path / "pairs.json"
    boxes = SAMPLES / "boxes"
    assert (
        lira("learn", boxes / "demo1.bag", boxes / "demo2.bag", "--pairs", "-o", task).exit_code
        == 0
    )
    pair = next(
        c
        for c in load(task)["segments"][1]["candidates"]
        if c["frames"] == ["box_green", "box_orange"]
    )
    assert pair["status"] == "valid"
    # The stack turned 0.5 rad between the demonstrations; a frame that only
    # knows the boxes' positions cannot follow that turn, so the spread is half
    # of it, and not whatever the millimetres of mocap noise would make it.
    assert pair["rotation_spread"] == pytest.approx(0.25, abs=0.02)

    s = Session(load_model(task), load_scene(boxes / "scenes" / "stack_moved.json", RoleSpec()))

    assert teacher.run(s, teacher.truth("boxes"), "label") == 0
