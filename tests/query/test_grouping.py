"""Projecting candidate goals into a scene, and grouping the goals that coincide."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from lira_cli.model import load_model
from lira_cli.query import group_goals, project_goals


def test_a_pair_goal_keeps_its_proportion_and_offset(learned: dict[str, Path]) -> None:
    model = load_model(learned["cucumber_box"])
    pair = next(c for c in model.segments[1].candidates if c.frames == ["box_left", "box_right"])
    left, right = np.eye(4), np.eye(4)
    right[:3, 3] = (0.6, 0.0, 0.0)  # three times the 0.2 m of the demonstration

    positions, _, available = project_goals(
        [pair], {"box_left": left, "box_right": right}, "panda_link0"
    )

    assert available[0]
    assert positions[0] == pytest.approx([0.3, 0.0, -0.02], abs=0.005)


def test_goals_group_by_connected_components() -> None:
    positions = np.array([[0.0, 0, 0], [0.04, 0, 0], [0.08, 0, 0], [1.0, 0, 0]])
    quats = np.tile([0.0, 0.0, 0.0, 1.0], (4, 1))

    # a-b and b-c are within 5 cm, a-c is not: still one group.
    assert group_goals(positions, quats, 0.05).tolist() == [0, 0, 0, 1]
    assert group_goals(positions, quats, 0.01).tolist() == [0, 1, 2, 3]
    turned = quats.copy()
    turned[1] = (0.0, 0.0, np.sin(0.5), np.cos(0.5))  # 1 rad about z
    assert group_goals(positions, turned, 0.05, angle=0.2).tolist() == [0, 1, 2, 3]
