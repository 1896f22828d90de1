"""Transforms, quaternions and pair frames: properties that must hold for any pose."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial.transform import Rotation

from lira_cli.geometry.transforms import (
    STACK_ANGLE,
    geodesic_angles,
    invert_transforms,
    mean_quaternion,
    normalize_quaternions,
    pair_frames,
    pq_from_transforms,
    slerp,
    transforms_from_pq,
)

finite = st.floats(-10.0, 10.0, allow_nan=False)
quats = arrays(np.float64, (5, 4), elements=st.floats(-1.0, 1.0)).filter(
    lambda q: bool((np.linalg.norm(q, axis=1) > 0.1).all())
)
points = arrays(np.float64, (5, 3), elements=finite)


@given(points, quats)
def test_transforms_round_trip_and_invert(p: np.ndarray, q: np.ndarray) -> None:
    unit, _ = normalize_quaternions(q)
    a2b = transforms_from_pq(p, unit)

    back_p, back_q = pq_from_transforms(a2b)
    assert np.allclose(back_p, p)
    assert np.allclose(np.abs(np.einsum("ni,ni->n", back_q, unit)), 1.0)
    assert np.allclose(invert_transforms(a2b) @ a2b, np.eye(4), atol=1e-9)


@given(quats, quats, arrays(np.float64, (5,), elements=st.floats(0.0, 1.0)))
def test_slerp_stays_on_the_arc(q0: np.ndarray, q1: np.ndarray, u: np.ndarray) -> None:
    a, _ = normalize_quaternions(q0)
    b, _ = normalize_quaternions(q1)

    mid = slerp(a, b, u)

    assert np.allclose(np.linalg.norm(mid, axis=1), 1.0)
    total = np.array([geodesic_angles(a[i : i + 1], b[i])[0] for i in range(5)])
    travelled = np.array([geodesic_angles(a[i : i + 1], mid[i])[0] for i in range(5)])
    assert np.allclose(travelled, u * total, atol=1e-6)


@given(quats)
def test_the_mean_ignores_quaternion_signs(q: np.ndarray) -> None:
    unit, _ = normalize_quaternions(q)
    flipped = unit * np.array([[1.0], [-1.0], [1.0], [-1.0], [1.0]])

    assert np.allclose(np.abs(mean_quaternion(unit) @ mean_quaternion(flipped)), 1.0)


def test_the_mean_of_nearby_rotations_is_between_them() -> None:
    rotations = Rotation.from_euler("z", [[0.1], [0.2], [0.3]]).as_quat()

    mean = mean_quaternion(rotations)

    assert Rotation.from_quat(mean).as_euler("xyz")[2] == pytest.approx(0.2)


@settings(max_examples=50)
@given(points, points)
def test_pair_frames_point_from_a_to_b_with_z_up(a: np.ndarray, b: np.ndarray) -> None:
    pair2base, lengths = pair_frames(a, b)

    rotations = pair2base[:, :3, :3]
    assert np.allclose(np.einsum("nji,njk->nik", rotations, rotations), np.eye(3), atol=1e-9)
    assert np.allclose(np.linalg.det(rotations), 1.0)
    assert np.allclose(pair2base[:, :3, 3], a)
    ok = lengths > 1e-3
    # b lies on the pair frame's x axis at |ab|.
    b_in_pair = (invert_transforms(pair2base) @ np.c_[b, np.ones(5)][..., None])[:, :3, 0]
    assert np.allclose(b_in_pair[ok], np.c_[lengths, np.zeros(5), np.zeros(5)][ok], atol=1e-9)
    # z as close to the base's z as x allows: no roll about x.
    level = ok & (np.abs(pair2base[:, 2, 0]) < np.cos(STACK_ANGLE))
    assert np.allclose(pair2base[level, 2, 1], 0.0, atol=1e-9)
