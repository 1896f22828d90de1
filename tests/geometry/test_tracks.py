"""Pose tracks: interpolation in time, and never across a gap longer than the tolerance."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from lira_cli.geometry.tracks import PoseTrack


def test_a_track_refuses_to_bridge_a_long_gap() -> None:
    times = np.array([0.0, 0.1, 0.2, 1.2, 1.3])
    track = PoseTrack(times, np.zeros((5, 3)), np.tile([0.0, 0.0, 0.0, 1.0], (5, 1)))

    assert track.find_gap(np.array([0.05, 0.15, 1.25]), max_gap=0.5) is None
    gap = track.find_gap(np.array([0.7]), max_gap=0.5)
    assert gap is not None
    assert (gap.before, gap.after) == (0.2, 1.2)
    # Outside the samples, the nearest is held within the tolerance only.
    assert track.find_gap(np.array([1.6]), max_gap=0.5) is None
    assert track.find_gap(np.array([2.0]), max_gap=0.5) is not None
    assert track.find_gap(np.array([-0.6]), max_gap=0.5) is not None


def test_interpolation_is_linear_in_position_and_slerp_in_rotation() -> None:
    quats = Rotation.from_euler("z", [[0.0], [1.0]]).as_quat()
    track = PoseTrack(np.array([0.0, 1.0]), np.array([[0.0, 0.0, 0.0], [1.0, 2.0, 0.0]]), quats)

    positions, rotations = track.at(np.array([0.25]))

    assert np.allclose(positions, [[0.25, 0.5, 0.0]])
    assert Rotation.from_quat(rotations[0]).as_euler("xyz")[2] == pytest.approx(0.25)
