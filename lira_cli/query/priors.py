"""Priors that order proposals (section 3 of the paper); they never eliminate.

- **Distance to the frame origin**: an object is reached or placed on, so a
  goal near its frame's origin is more likely than one far from it. A
  candidate's weight falls off as ``exp(-d / ORIGIN_SCALE)`` with the
  distance ``d`` from its goal to its frame's origin; for a pair of frames,
  to the segment between their two origins (a goal between two objects).
- **Temporal consistency**: a segment tends to use the frame of the previous
  grasp or release (a retreat after a release is relative to where the
  object was put). Candidates on such a frame weigh :data:`TEMPORAL_FACTOR`
  times more.

A group's weight is the sum of its members' weights: with equal weights,
the most likely group is the largest, as in the paper.
"""

from __future__ import annotations

from collections.abc import Collection, Sequence

import numpy as np

from ..geometry.transforms import FloatArray
from ..model import Candidate

#: Distance (m) over which the origin prior's weight falls by a factor e.
ORIGIN_SCALE = 0.02
#: Weight factor of candidates on the frame of the previous grasp or release.
TEMPORAL_FACTOR = 2.0


def _to_segment(point: FloatArray, a: FloatArray, b: FloatArray) -> float:
    ab = b - a
    length2 = float(ab @ ab)
    u = 0.0 if length2 == 0.0 else min(max(float((point - a) @ ab) / length2, 0.0), 1.0)
    return float(np.linalg.norm(point - (a + u * ab)))


def origin_distances(
    candidates: Sequence[Candidate],
    positions: FloatArray,
    frame2base: dict[str, FloatArray],
    base: str,
) -> FloatArray:
    """``(n,)`` distance from each goal ``positions (n, 3)`` to its frame's origin.

    For a pair, the distance to the segment between the two frames' origins.
    """
    distances = np.full(len(candidates), np.inf)
    for i, candidate in enumerate(candidates):
        origins = [
            np.zeros(3) if f == base else frame2base[f][:3, 3]
            for f in candidate.frames
            if f == base or f in frame2base
        ]
        if len(origins) == 2:
            distances[i] = _to_segment(positions[i], origins[0], origins[1])
        elif origins:
            distances[i] = float(np.linalg.norm(positions[i] - origins[0]))
    return distances


def weights(
    candidates: Sequence[Candidate], distances: FloatArray, previous: Collection[str]
) -> FloatArray:
    """``(n,)`` prior weight of each candidate (relative: only their order and sums matter)."""
    temporal = np.array([bool(set(c.frames) & set(previous)) for c in candidates], dtype=bool)
    w = np.exp(-np.where(np.isfinite(distances), distances, 1e3) / ORIGIN_SCALE)
    return np.asarray(np.where(temporal, TEMPORAL_FACTOR * w, w), dtype=np.float64)
