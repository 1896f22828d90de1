"""Model poses and numpy arrays, both ways: the one place they are converted.

A :class:`~lira_cli.model.task.Pose` holds plain floats (position in metres,
quaternion x y z w); arrays follow :mod:`lira_cli.geometry.transforms`.
"""

from __future__ import annotations

from collections.abc import Sequence
from itertools import chain

import numpy as np
import numpy.typing as npt

from ..geometry.transforms import FloatArray, pq_from_transforms, transforms_from_pq
from .task import Pose


def pose_from_pq(position: npt.ArrayLike, quaternion: npt.ArrayLike) -> Pose:
    """A model pose from a ``(3,)`` position and a ``(4,)`` unit quaternion."""
    p = np.asarray(position, dtype=np.float64).reshape(3)
    q = np.asarray(quaternion, dtype=np.float64).reshape(4)
    return Pose(
        position=(float(p[0]), float(p[1]), float(p[2])),
        orientation=(float(q[0]), float(q[1]), float(q[2]), float(q[3])),
    )


def pose_from_transform(transform: FloatArray) -> Pose:
    """A model pose from a ``(4, 4)`` transform (quaternion in canonical sign)."""
    positions, quats = pq_from_transforms(np.asarray(transform, dtype=np.float64)[np.newaxis])
    return pose_from_pq(positions[0], quats[0])


def transforms_from_poses(poses: Sequence[Pose]) -> FloatArray:
    """``(n, 4, 4)`` transforms of model poses."""
    n = len(poses)
    # fromiter over the flattened tuples: half the time of np.array's nested sequences.
    positions = chain.from_iterable([p.position for p in poses])
    orientations = chain.from_iterable([p.orientation for p in poses])
    return transforms_from_pq(
        np.fromiter(positions, dtype=np.float64, count=3 * n).reshape(-1, 3),
        np.fromiter(orientations, dtype=np.float64, count=4 * n).reshape(-1, 4),
    )
