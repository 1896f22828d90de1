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
from ..model import Candidate, TaskModel, transforms_from_poses

IntArray = npt.NDArray[np.int64]
BoolArray = npt.NDArray[np.bool_]

#: Distance (m) over which the origin prior's weight falls by a factor e.
ORIGIN_SCALE = 0.02
#: Weight factor of candidates on the frame of the previous grasp or release.
TEMPORAL_FACTOR = 2.0
#: Weight factor of a pair with a frame that stays put.
STATIC_PAIR_FACTOR = 0.25


@dataclass(frozen=True)
class FrameColumns:
    """The frames of candidates as columns, read once: each candidate's first and last frame
    (the same for a single frame) as rows of ``names``, and how many frames it has.

    Integer rows, not names: a scene's lookups are then one small table per question
    (:meth:`rows`, :meth:`among`) indexed by every candidate at once.
    """

    names: tuple[str, ...]
    first: IntArray
    last: IntArray
    count: IntArray

    @classmethod
    def of(cls, candidates: Sequence[Candidate] | FrameColumns) -> FrameColumns:
        """The columns of ``candidates`` (columns already made are taken as they are)."""
        if isinstance(candidates, FrameColumns):
            return candidates
        frames = [c.frames for c in candidates]
        firsts = [f[0] for f in frames]
        lasts = [f[-1] for f in frames]
        index = {name: i for i, name in enumerate(dict.fromkeys(firsts + lasts))}
        n = len(frames)
        return cls(
            tuple(index),
            np.fromiter(map(index.__getitem__, firsts), dtype=np.int64, count=n),
            np.fromiter(map(index.__getitem__, lasts), dtype=np.int64, count=n),
            np.fromiter(map(len, frames), dtype=np.int64, count=n),
        )

    def __len__(self) -> int:
        return len(self.count)

    def take(self, rows: IntArray) -> FrameColumns:
        """The columns of these rows."""
        return FrameColumns(self.names, self.first[rows], self.last[rows], self.count[rows])

    def rows(self, index: dict[str, int]) -> tuple[IntArray, IntArray]:
        """``(n,)`` twice: the row in ``index`` of each first and last frame, -1 where it has none."""
        table = np.fromiter(
            map(index.get, self.names, repeat(-1)), dtype=np.int64, count=len(self.names)
        )
        return table[self.first], table[self.last]

    def among(self, wanted: Collection[str]) -> tuple[BoolArray, BoolArray]:
        """``(n,)`` twice: each first and last frame is one of ``wanted``."""
        table = np.fromiter(
            map(set(wanted).__contains__, self.names), dtype=bool, count=len(self.names)
        )
        return table[self.first], table[self.last]

    def find(self, frames: Sequence[str]) -> IntArray:
        """Rows of the candidates on exactly ``frames``, in order."""
        if not 1 <= len(frames) <= 2 or not set(frames) <= set(self.names):
            return np.zeros(0, dtype=np.int64)
        first, last = self.names.index(frames[0]), self.names.index(frames[-1])
        found = (self.count == len(frames)) & (self.first == first) & (self.last == last)
        return np.flatnonzero(found).astype(np.int64)

    def either(self, wanted: Collection[str]) -> BoolArray:
        """``(n,)`` a candidate has one of ``wanted`` among its frames."""
        first, last = self.among(wanted)
        return first | last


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
    a_rows, b_rows = FrameColumns.of(candidates).rows(index)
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
    w[c.either(previous)] *= TEMPORAL_FACTOR
    w[(c.count == 2) & c.either(static)] *= STATIC_PAIR_FACTOR
    return np.asarray(w, dtype=np.float64)


def supports(candidates: Sequence[Candidate] | FrameColumns, static: Collection[str]) -> IntArray:
    """``(n,)`` one number per set of moving frames a candidate depends on.

    Candidates on the same moving frames (``box`` and ``box+camera`` where the
    camera stays put) predict the same goal wherever those frames are: a
    group counts them once.
    """
    c = FrameColumns.of(candidates)
    if len(c) == 0:
        return np.zeros(0, dtype=np.int64)
    first_static, last_static = c.among(static)
    # The moving frames of each candidate as a sorted pair of rows, -1 for none, as one key.
    a = np.where(first_static, -1, c.first)
    b = np.where(last_static | (c.count < 2), -1, c.last)
    width = len(c.names) + 1
    keys = (np.minimum(a, b) + 1) * width + np.maximum(a, b) + 1
    # Numbered in the order they first appear.
    _, first_seen, inverse = np.unique(keys, return_index=True, return_inverse=True)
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


def starting_poses(model: TaskModel) -> list[dict[str, FloatArray]]:
    """Per demonstration, the frames' poses (base frame) as it started."""
    return [
        dict(
            zip(
                d.segments[0].frame_poses,
                transforms_from_poses(list(d.segments[0].frame_poses.values())),
                strict=True,
            )
        )
        for d in model.demonstrations
        if d.segments and d.segments[0].frame_poses
    ]
