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

- **Pairs need two objects**: a pair with a frame that stays put (the base,
  a camera on its mount) mostly repeats what its other frame predicts and is
  rarely what a teacher means; it weighs :data:`STATIC_PAIR_FACTOR` as much.

A group's weight is the sum of its members' weights, counting once the
candidates that differ only by frames that stay put (``box+camera`` and
``box`` predict the same goal wherever the camera is fixed): with equal
weights, the most likely group is the largest, as in the paper.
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
#: Weight factor of a pair with a frame that stays put.
STATIC_PAIR_FACTOR = 0.25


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
    candidates: Sequence[Candidate],
    distances: FloatArray,
    previous: Collection[str],
    static: Collection[str] = (),
) -> FloatArray:
    """``(n,)`` prior weight of each candidate (relative: only their order and sums matter).

    Args:
        candidates: The candidates.
        distances: Their goals' distances to their frames' origins.
        previous: Frames of the previous grasp or release.
        static: Frames that stay put (the base, frames that never moved).
    """
    w = np.exp(-np.where(np.isfinite(distances), distances, 1e3) / ORIGIN_SCALE)
    for i, c in enumerate(candidates):
        if set(c.frames) & set(previous):
            w[i] *= TEMPORAL_FACTOR
        if len(c.frames) == 2 and set(c.frames) & set(static):
            w[i] *= STATIC_PAIR_FACTOR
    return np.asarray(w, dtype=np.float64)


def group_weight(
    candidates: Sequence[Candidate], member_weights: FloatArray, static: Collection[str]
) -> float:
    """Sum of the members' weights, the heaviest of each set of candidates on the same moving frames."""
    best: dict[tuple[str, ...], float] = {}
    for c, w in zip(candidates, member_weights.tolist(), strict=True):
        support = tuple(sorted(set(c.frames) - set(static)))
        best[support] = max(best.get(support, 0.0), float(w))
    return float(sum(best.values()))


def static_frames(
    frame2base: dict[str, FloatArray],
    demonstrated: Sequence[dict[str, FloatArray]],
    base: str,
    tolerance: float = 0.01,
) -> set[str]:
    """The base and the frames that are where every demonstration had them (within ``tolerance`` m)."""
    static = {base}
    for name, pose in frame2base.items():
        seen = [d[name] for d in demonstrated if name in d]
        if seen and all(np.linalg.norm(p[:3, 3] - pose[:3, 3]) <= tolerance for p in seen):
            static.add(name)
    return static
