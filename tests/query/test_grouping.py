"""Projecting candidate goals into a scene, and grouping the goals that coincide."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from lira_cli.geometry.transforms import geodesic_angles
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


def test_goals_group_in_balls_of_half_the_grouping_distance() -> None:
    # Goals 4 cm apart in a row: connected components would chain all three into one group.
    positions = np.array([[0.0, 0, 0], [0.04, 0, 0], [0.08, 0, 0], [1.0, 0, 0]])
    quats = np.tile([0.0, 0.0, 0.0, 1.0], (4, 1))

    assert group_goals(positions, quats, 0.025).tolist() == [0, 1, 2, 3]
    # Centred on the best ranked goal (the middle one), a ball of 5 cm takes both neighbours.
    assert group_goals(positions, quats, 0.05, order=[1, 0, 2, 3]).tolist() == [0, 0, 0, 1]
    assert group_goals(positions, quats, 0.05).tolist() == [0, 0, 1, 2]
    turned = quats.copy()
    turned[1] = (0.0, 0.0, np.sin(0.5), np.cos(0.5))  # 1 rad about z
    assert group_goals(positions, turned, 0.05, angle=0.2, order=[1, 0, 2, 3]).tolist() == [
        1,
        0,
        2,
        3,
    ]


@settings(max_examples=60, deadline=None)
@given(
    arrays(np.float64, (30, 3), elements=st.floats(-0.2, 0.2)),
    st.floats(0.01, 0.2),
    st.permutations(list(range(30))),
)
def test_every_member_lies_within_half_the_distance_of_its_centre(
    positions: np.ndarray, distance: float, order: list[int]
) -> None:
    quats = np.tile([0.0, 0.0, 0.0, 1.0], (30, 1))

    labels = group_goals(positions, quats, distance / 2, order=order)

    assert (labels >= 0).all()
    centres: dict[int, int] = {}
    for row in order:  # the first of each label in rank order is its centre
        centres.setdefault(int(labels[row]), row)
    for row, label in enumerate(labels.tolist()):
        gap = np.linalg.norm(positions[row] - positions[centres[label]])
        assert gap <= distance / 2 + 1e-12


def _one_centre_at_a_time(
    positions: np.ndarray, quats: np.ndarray, radius: float, angle: float | None, order: np.ndarray
) -> np.ndarray:
    """The greedy balls as written down: one centre at a time, every distance computed."""
    labels = np.full(len(positions), -1)
    label = 0
    for centre in order.tolist():
        if labels[centre] >= 0:
            continue
        near = (labels < 0) & (np.linalg.norm(positions - positions[centre], axis=1) <= radius)
        if angle is not None:
            near &= geodesic_angles(quats, quats[centre]) <= angle / 2 + 1e-12
        near[centre] = True
        labels[near] = label
        label += 1
    return labels


@pytest.mark.parametrize("angle", [None, 0.3])
def test_grouping_many_centres_at_once_forms_the_groups_of_one_at_a_time(
    angle: float | None,
) -> None:
    # Dense clusters, where the centres looked up together group each other, among goals
    # scattered alone.
    rng = np.random.default_rng(7)
    clusters = rng.uniform(-0.3, 0.3, (12, 3))
    positions = np.vstack(
        [
            clusters[rng.integers(0, 12, 1500)] + rng.normal(0.0, 0.01, (1500, 3)),
            rng.uniform(-0.5, 0.5, (500, 3)),
        ]
    )
    quats = rng.normal(size=(2000, 4))
    quats /= np.linalg.norm(quats, axis=1, keepdims=True)
    order = rng.permutation(2000)
    for radius in (0.005, 0.02, 0.08):
        expected = _one_centre_at_a_time(positions, quats, radius, angle, order)
        assert group_goals(positions, quats, radius, angle, order).tolist() == expected.tolist()
