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
from dataclasses import dataclass
from itertools import repeat

import numpy as np
import numpy.typing as npt

from ..geometry.transforms import FloatArray
from ..model import Candidate

IntArray = npt.NDArray[np.int64]

#: Distance (m) over which the origin prior's weight falls by a factor e.
ORIGIN_SCALE = 0.02
#: Weight factor of candidates on the frame of the previous grasp or release.
TEMPORAL_FACTOR = 2.0
#: Weight factor of a pair with a frame that stays put.
STATIC_PAIR_FACTOR = 0.25


@dataclass(frozen=True)
class FrameColumns:
    """The frames of candidates as columns, read once: each candidate's first and last frame
    (the same for a single frame) and how many frames it has."""

    first: npt.NDArray[np.object_]
    last: npt.NDArray[np.object_]
    count: IntArray

    @classmethod
    def of(cls, candidates: Sequence[Candidate] | FrameColumns) -> FrameColumns:
        """The columns of ``candidates`` (columns already made are taken as they are)."""
        if isinstance(candidates, FrameColumns):
            return candidates
        frames = [c.frames for c in candidates]
        first = np.empty(len(frames), dtype=object)
        last = np.empty(len(frames), dtype=object)
        first[:] = [f[0] for f in frames]
        last[:] = [f[-1] for f in frames]
        count = np.fromiter(map(len, frames), dtype=np.int64, count=len(frames))
        return cls(first, last, count)

    def __len__(self) -> int:
        return len(self.count)

    def take(self, rows: IntArray) -> FrameColumns:
        """The columns of these rows."""
        return FrameColumns(self.first[rows], self.last[rows], self.count[rows])


def name_rows(names: npt.NDArray[np.object_], index: dict[str, int]) -> IntArray:
    """``(n,)`` the row of each name in ``index``, -1 where it has none."""
    return np.fromiter(map(index.get, names, repeat(-1)), dtype=np.int64, count=len(names))


def _among(names: npt.NDArray[np.object_], wanted: Collection[str]) -> npt.NDArray[np.bool_]:
    return np.fromiter(map(set(wanted).__contains__, names), dtype=bool, count=len(names))


def origin_distances(
    candidates: Sequence[Candidate] | FrameColumns,
    positions: FloatArray,
    frame2base: dict[str, FloatArray],
    base: str,
) -> FloatArray:
    """``(n,)`` distance from each goal ``positions (n, 3)`` to its frame's origin.

    For a pair, the distance to the segment between the two frames' origins.
    """
    n = len(candidates)
    distances = np.full(n, np.inf)
    if n == 0:
        return distances
    origins = {base: np.zeros(3), **{f: p[:3, 3] for f, p in frame2base.items()}}
    index = {name: i for i, name in enumerate(origins)}
    # One row of NaN for the frames absent; a, b (n, 3): each candidate's origins (b is a
    # for a single frame).
    table = np.vstack([*origins.values(), np.full(3, np.nan)])
    columns = FrameColumns.of(candidates)
    a_rows, b_rows = name_rows(columns.first, index), name_rows(columns.last, index)
    a = table[np.where(a_rows >= 0, a_rows, len(origins))]
    b = table[np.where(b_rows >= 0, b_rows, len(origins))]
    ab = b - a
    length2 = np.einsum("ni,ni->n", ab, ab)
    with np.errstate(invalid="ignore", divide="ignore"):
        u = np.where(length2 > 0, np.einsum("ni,ni->n", positions - a, ab) / length2, 0.0)
    nearest = a + u.clip(0.0, 1.0)[:, np.newaxis] * ab
    found = np.linalg.norm(positions - nearest, axis=1)
    return np.where(np.isfinite(found), found, np.inf)


def weights(
    candidates: Sequence[Candidate] | FrameColumns,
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
    c = FrameColumns.of(candidates)
    w[_among(c.first, previous) | _among(c.last, previous)] *= TEMPORAL_FACTOR
    w[(c.count == 2) & (_among(c.first, static) | _among(c.last, static))] *= STATIC_PAIR_FACTOR
    return np.asarray(w, dtype=np.float64)


def supports(candidates: Sequence[Candidate] | FrameColumns, static: Collection[str]) -> IntArray:
    """``(n,)`` one number per set of moving frames a candidate depends on.

    Candidates on the same moving frames (``box`` and ``box+camera`` where the
    camera stays put) predict the same goal wherever those frames are: a
    group counts them once.
    """
    c = FrameColumns.of(candidates)
    index = {name: i for i, name in enumerate(dict.fromkeys([*c.first, *c.last]))}
    # The moving frames of each candidate as a sorted pair of rows, -1 for none.
    a = np.where(_among(c.first, static), -1, name_rows(c.first, index))
    b = np.where(_among(c.last, static) | (c.count < 2), -1, name_rows(c.last, index))
    pairs = np.stack([np.minimum(a, b), np.maximum(a, b)], axis=1)
    if len(pairs) == 0:
        return np.zeros(0, dtype=np.int64)
    # Numbered in the order they first appear.
    _, first_seen, inverse = np.unique(pairs, axis=0, return_index=True, return_inverse=True)
    rank = np.empty(len(first_seen), dtype=np.int64)
    rank[np.argsort(first_seen, kind="stable")] = np.arange(len(first_seen))
    return rank[inverse.reshape(-1)]


def group_weights(
    labels: IntArray, member_weights: FloatArray, support: IntArray, count: int
) -> FloatArray:
    """``(count,)`` per group, the sum over its supports of the heaviest member on each.

    Rows with a negative label belong to no group.
    """
    rows = np.flatnonzero(labels >= 0)
    if len(rows) == 0:
        return np.zeros(count)
    # The heaviest weight of every (group, support) pair, then summed per group.
    keys = labels[rows] * (int(support.max()) + 1) + support[rows]
    unique, inverse = np.unique(keys, return_inverse=True)
    heaviest = np.zeros(len(unique))
    np.maximum.at(heaviest, inverse, member_weights[rows])
    totals = np.bincount(unique // (int(support.max()) + 1), weights=heaviest, minlength=count)
    return np.asarray(totals, dtype=np.float64)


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
