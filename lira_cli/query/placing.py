"""Candidates placed in a scene: their goals in the base frame, the priors' weights, the rank.

Arrays in, arrays out: positions ``(n, 3)`` and quaternions ``(n, 4)`` in
the base frame, one row per candidate (see :mod:`.grouping` for what is done
with them).
"""

from __future__ import annotations

from collections.abc import Collection, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..arrays import BoolArray, IntArray
from ..errors import SceneError
from ..geometry.transforms import (
    DEGENERATE_LENGTH,
    FloatArray,
    canonical_quaternions,
    matrix_quaternions,
    pair_frames,
)
from ..learn.ranking import VALID, doubtful
from ..model import Candidate, Segment
from .priors import origin_distances, supports, weights
from .table import CandidateTable

if TYPE_CHECKING:
    from .groups import Grouped


def project_goals(
    candidates: Sequence[Candidate] | CandidateTable,
    frame2base: dict[str, FloatArray],
    base: str,
) -> tuple[FloatArray, FloatArray, BoolArray]:
    """Project candidates' relative goals into the base frame with the frames' current poses.

    Args:
        candidates: Candidates of one segment, or their table.
        frame2base: Current ``(4, 4)`` pose of every frame present, by name.
        base: The base frame (always present, the identity).

    Returns:
        ``(positions (n, 3), quaternions (n, 4), available (n,))``; a candidate is
        unavailable when one of its frames is absent, or a pair's two frames
        coincide in this scene. Unavailable rows are NaN.
    """
    goals = place_goals(CandidateTable.of(candidates), frame2base, base)
    quats = np.full((len(goals.positions), 4), np.nan)
    rows = np.flatnonzero(goals.available)
    quats[rows] = goals.quaternions(rows)
    return goals.positions, quats, goals.available


@dataclass(frozen=True)
class Goals:
    """Candidates' goals in the base frame: the positions, and the orientations on demand
    (a question needs those of its groups' centres only).

    Attributes:
        positions: ``(n, 3)`` goal positions, NaN where the candidate cannot be placed.
        frames: ``(n, 3, 3)`` the orientation of each candidate's frame (or pair frame).
        relative: ``(n, 3, 3)`` the orientation of each goal in its frame.
        available: ``(n,)`` the candidate can be placed.
    """

    positions: FloatArray
    frames: FloatArray
    relative: FloatArray
    available: BoolArray

    def take(self, rows: IntArray) -> Goals:
        """The goals of these rows."""
        return Goals(
            self.positions[rows], self.frames[rows], self.relative[rows], self.available[rows]
        )

    def quaternions(self, rows: IntArray | Sequence[int]) -> FloatArray:
        """``(len(rows), 4)`` the goal orientations of these rows (canonical sign)."""
        rows = np.asarray(rows, dtype=np.int64)
        return canonical_quaternions(matrix_quaternions(self.frames[rows] @ self.relative[rows]))


def place_goals(table: CandidateTable, frame2base: dict[str, FloatArray], base: str) -> Goals:
    """The goals of a table's candidates in the base frame (see :func:`project_goals`)."""
    n = len(table)
    frames = np.full((n, 3, 3), np.nan)
    origins = np.full((n, 3), np.nan)
    # offsets (n, 3): each goal's position in its frame, in metres
    offsets = table.goals[:, :3, 3].copy()
    if n:
        poses = dict(frame2base)
        poses[base] = np.eye(4)
        index = {name: i for i, name in enumerate(poses)}
        frame_poses = np.stack(list(poses.values()))
        c = table.columns
        a, b = c.rows(index)
        single = (c.count == 1) & (a >= 0)
        pair = (c.count == 2) & (a >= 0) & (b >= 0)
        frames[single] = frame_poses[a[single], :3, :3]
        origins[single] = frame_poses[a[single], :3, 3]
        if pair.any():
            pair2base, lengths = pair_frames(
                frame_poses[a[pair], :3, 3], frame_poses[b[pair], :3, 3]
            )
            pair2base[lengths <= DEGENERATE_LENGTH] = np.nan
            frames[pair] = pair2base[:, :3, :3]
            origins[pair] = pair2base[:, :3, 3]
            # The stored x is a proportion of |ab|: the goal keeps its place along the line.
            offsets[pair, 0] *= lengths
    # positions = frame rotation @ offset + frame origin, written out (a batched matmul of
    # 3x3 matrices by vectors is slower than these sums)
    positions = np.empty((n, 3))
    for i in range(3):
        positions[:, i] = (
            frames[:, i, 0] * offsets[:, 0]
            + frames[:, i, 1] * offsets[:, 1]
            + frames[:, i, 2] * offsets[:, 2]
            + origins[:, i]
        )
    # A frame that cannot be placed is NaN, and so is every position computed from it.
    available = np.asarray(np.isfinite(positions).all(axis=1), dtype=bool)
    return Goals(positions, frames, table.goals[:, :3, :3], available)


@dataclass
class Placed:
    """The candidates of a segment that can be placed in the scene.

    Attributes:
        indices: ``(n,)`` candidate indices in the segment.
        goals: Their goals in the base frame (:attr:`positions`, :meth:`quaternions`).
        weights: ``(n,)`` prior weights.
        distances: ``(n,)`` goal distance to the nearest origin of the candidate's frames.
        doubtful: ``(n,)`` ruled out by the variance test only, and kept to confirm.
        supports: ``(n,)`` one number per set of moving frames a candidate depends on.
        variances: ``(n,)`` their variances (inf with one demonstration).
        table: The table of all the segment's candidates (rows are candidate indices).
        order: Rows from the best ranked, once :func:`rank_order` has been asked.
        grouped: The last grouping :func:`candidate_groups` made of these candidates.
    """

    indices: IntArray
    goals: Goals
    weights: FloatArray
    distances: FloatArray
    doubtful: BoolArray
    supports: IntArray
    variances: FloatArray
    table: CandidateTable
    order: IntArray | None = None
    grouped: Grouped | None = None

    @property
    def positions(self) -> FloatArray:
        """``(n, 3)`` the goals' positions in the base frame."""
        return self.goals.positions

    def quaternions(self, rows: IntArray | Sequence[int]) -> FloatArray:
        """``(len(rows), 4)`` the goal orientations of these rows (canonical sign)."""
        return self.goals.quaternions(rows)

    def rows(self, candidates: Collection[int]) -> IntArray:
        """Rows of these candidate indices, in order (indices not placed have none)."""
        wanted = np.fromiter(candidates, dtype=np.int64, count=len(candidates))
        # row_of (candidates in the segment + 1,): each index's row, -1 for none
        row_of = np.full(len(self.table) + 1, -1, dtype=np.int64)
        row_of[self.indices] = np.arange(len(self.indices))
        found = row_of[np.where((wanted >= 0) & (wanted < len(self.table)), wanted, -1)]
        taken = np.zeros(len(self.indices), dtype=bool)
        taken[found[found >= 0]] = True
        return np.flatnonzero(taken).astype(np.int64)


def place_candidates(
    segment: Segment,
    frame2base: dict[str, FloatArray],
    base: str,
    source: str,
    previous: Collection[str] = (),
    static: Collection[str] = (),
    demonstrations: int = 1,
    table: CandidateTable | None = None,
) -> Placed:
    """The valid candidates of a segment, and the doubtful ones, placed in a scene.

    Args:
        segment: The segment.
        frame2base: ``(4, 4)`` poses of the frames that are free in the scene.
        base: The base frame.
        source: The scene, for messages.
        previous: Frames of the previous grasp or release (temporal prior).
        static: Frames that stay put (pairs with them weigh less).
        demonstrations: How many the task was learned from: with two or more, the
            candidates ruled out by variance alone but not beyond doubt are placed too,
            to confirm (:func:`~lira_cli.learn.ranking.doubtful`).
        table: The table of the segment's candidates, if it was read already (and kept
            in step with their statuses since).

    Raises:
        SceneError: No valid candidate is left, or none can be placed in this scene.
    """
    candidates = segment.candidates
    table = table if table is not None else CandidateTable.of(candidates)
    is_valid = table.codes == VALID
    valid = np.flatnonzero(is_valid)
    if len(valid) == 0:
        msg = (
            f"{source}: segment {segment.index} has no valid candidate left in the task "
            "(every one was eliminated); learn the task again"
        )
        raise SceneError(msg)
    doubted = doubtful(table.codes, table.variances, table.spread(base), demonstrations)
    chosen = np.concatenate([valid, doubted[~is_valid[doubted]]])
    chosen_table = table.take(chosen)
    goals = place_goals(chosen_table, frame2base, base)
    available = goals.available
    if not available[: len(valid)].any():
        missing = sorted(
            {
                f
                for i in valid.tolist()
                for f in candidates[i].frames
                if f not in frame2base and f != base
            }
        )
        why = (
            f"they need {', '.join(missing)}, which the scene does not have (or which is in the gripper)"
            if missing
            else "their pairs of frames coincide in this scene"
        )
        msg = f"{source}: segment {segment.index} has no valid candidate in this scene: {why}"
        raise SceneError(msg)
    rows = np.flatnonzero(available)
    # Mostly every candidate can be placed: then no copies.
    everything = len(rows) == len(chosen)
    kept = chosen_table if everything else chosen_table.take(rows)
    placed = goals if everything else goals.take(rows)
    distances = origin_distances(kept.columns, placed.positions, frame2base, base)
    return Placed(
        indices=chosen[rows],
        goals=placed,
        weights=weights(kept.columns, distances, previous, static),
        distances=distances,
        doubtful=rows >= len(valid),
        supports=supports(kept.columns, static),
        variances=np.where(np.isnan(kept.variances), np.inf, kept.variances),
        table=table,
    )


def rank_order(placed: Placed) -> IntArray:
    """Rows from the best ranked: valid before doubtful, higher prior weight, lower variance.

    The variances of valid candidates passed the same test: between them the
    difference is noise, and the priors decide. Computed once per placement.
    """
    if placed.order is None:
        # Without a variance (one demonstration) every candidate ranks alike on it.
        variances = np.where(np.isfinite(placed.variances), placed.variances, 0.0)
        # lexsort sorts by the last key first: doubtful, then weight, variance, model order.
        placed.order = np.lexsort(
            (placed.indices, variances, -placed.weights, placed.doubtful.astype(np.int64))
        )
    return placed.order
