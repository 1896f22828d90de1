"""Candidates projected into the scene and grouped where their goals coincide (C.3).

A group is built around one member's goal, the best ranked candidate not yet
grouped, as a ball of radius D/2 (half the grouping distance): every member
lies within D/2 of the goal executed for the group, so the group's diameter
is at most D as the paper asks, and a "yes" never executes a goal more than
D/2 from the candidate the teacher meant. The goal executed is exactly the
centre's goal, never an average that no candidate predicts.

Arrays in, arrays out: positions ``(n, 3)`` and quaternions ``(n, 4)`` in
the base frame, one row per candidate.
"""

from __future__ import annotations

from collections.abc import Collection, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.spatial import cKDTree

from ..errors import SceneError
from ..geometry.transforms import (
    DEGENERATE_LENGTH,
    FloatArray,
    canonical_quaternions,
    geodesic_angles,
    matrix_quaternions,
    pair_frames,
)
from ..learn.ranking import VALID, doubtful
from ..model import Candidate, Pose, Segment, TaskModel, pose_from_pq, transforms_from_poses
from .priors import group_weights, origin_distances, supports, weights
from .settings import QuerySettings
from .table import CandidateTable

BoolArray = npt.NDArray[np.bool_]
IntArray = npt.NDArray[np.int64]

#: At most this many would-be centres of groups are looked up at once.
BATCH = 256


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


def group_goals(
    positions: FloatArray,
    quats: FloatArray | None,
    radius: float,
    angle: float | None = None,
    order: Sequence[int] | IntArray | None = None,
) -> IntArray:
    """Greedy balls: each group centred on the best ranked goal not yet grouped.

    Args:
        positions: ``(n, 3)`` goals.
        quats: ``(n, 4)`` their orientations (needed only with ``angle``).
        radius: Members lie within this distance of their centre (the group radius, D/2).
        angle: If given, members also turn at most ``angle / 2`` from their centre.
        order: Candidate rows from the best ranked; default ``0 .. n-1``.

    Returns:
        ``(n,)`` group labels, numbered in the order the groups were formed;
        the first row of each label in ``order`` is its centre.
    """
    n = len(positions)
    labels = np.full(n, -1, dtype=np.int64)
    if n == 0:
        return labels
    # Built for a few hundred lookups, not millions: a plain tree builds in half the time.
    tree = cKDTree(positions, balanced_tree=False, compact_nodes=False)
    ranked = np.arange(n) if order is None else np.asarray(order, dtype=np.int64).reshape(-1)
    free = np.ones(n, dtype=bool)
    label, at, size = 0, 0, 16
    while at < len(ranked):
        # The next rows not yet grouped, in rank order: the centres to be, unless one of
        # them groups another first. One query for them all costs a fraction of one each.
        window = ranked[at : at + 4 * size]
        ungrouped = np.flatnonzero(free[window])[:size]
        if len(ungrouped) == 0:
            at += len(window)
            continue
        at += int(ungrouped[-1]) + 1
        batch = window[ungrouped]
        balls = tree.query_ball_point(positions[batch], radius, return_sorted=False)
        centres = 0
        for centre, ball in zip(batch.tolist(), balls, strict=True):
            if not free[centre]:
                continue  # grouped by a centre earlier in its batch
            centres += 1
            if len(ball) > 1:
                near = np.array(ball, dtype=np.int64)
                near = near[free[near]]
                if angle is not None:
                    assert quats is not None, "grouping by angle needs the orientations"
                    near = near[geodesic_angles(quats[near], quats[centre]) <= angle / 2.0 + 1e-12]
                labels[near] = label
                free[near] = False
            labels[centre] = label
            free[centre] = False
            label += 1
        # Mostly centres: take more at once; mostly grouped already by then: fewer.
        size = min(BATCH, 2 * size) if 4 * centres > 3 * len(batch) else max(2, size // 2)
    return labels


@dataclass(slots=True)
class Group:
    """Candidates whose goals coincide in the scene, around one of them.

    Attributes:
        members: Indices of the candidates in their segment, the centre first.
        position: ``(3,)`` the centre's goal position, executed for the group (base frame).
        quaternion: ``(4,)`` its orientation.
        segment: The segment the members are candidates of.
        variance: The lowest variance among the members (0 with one demonstration).
        weight: The members' prior weight (see :func:`~.priors.group_weights`).
        origin_distance: Distance (m) from the centre's goal to its frame's origin.
        doubtful: Every member was ruled out by the variance test alone (a group
            the demonstrations do not prefer, asked about only to confirm).
    """

    members: list[int]
    position: FloatArray
    quaternion: FloatArray
    segment: Segment
    variance: float
    weight: float
    origin_distance: float
    doubtful: bool = False

    @property
    def frames(self) -> list[list[str]]:
        """Each member's frame names, the centre first."""
        candidates = self.segment.candidates
        return [list(candidates[i].frames) for i in self.members]

    @property
    def centre_frames(self) -> list[str]:
        """The frame names of the centre, whose goal is executed."""
        return list(self.segment.candidates[self.members[0]].frames)

    @property
    def goal(self) -> Pose:
        """The goal executed for the group."""
        return pose_from_pq(self.position, self.quaternion)

    @property
    def centre(self) -> int:
        """Index in the segment of the candidate whose goal is executed."""
        return self.members[0]


@dataclass(frozen=True)
class Grouped:
    """A grouping of some of a segment's placed candidates.

    Attributes:
        taken: ``(n,)`` the rows grouped.
        labels: ``(n,)`` each row's group (-1 for rows not taken).
        groups: The groups, in the order they were formed (rank order).
        key: The grouping radius and angle it was made with.
    """

    taken: BoolArray
    labels: IntArray
    groups: list[Group]
    key: tuple[float, float | None]

    def without(self, taken: BoolArray) -> Grouped | None:
        """The same grouping of fewer rows, when the rows left out are whole groups; else None.

        Greedy balls formed in rank order: a group's members never become centres, so
        taking whole groups away leaves every other group as it was (centre, members,
        weight). An answer that eliminates the group proposed regroups at no cost.
        """
        if (taken & ~self.taken).any():
            return None
        gone = np.unique(self.labels[self.taken & ~taken])
        if np.isin(self.labels[taken], gone).any():
            return None
        keep = np.ones(len(self.groups), dtype=bool)
        keep[gone] = False
        renumber = np.cumsum(keep) - 1
        labels = np.where(taken, renumber[np.maximum(self.labels, 0)], -1)
        groups = [g for g, kept in zip(self.groups, keep.tolist(), strict=True) if kept]
        return Grouped(taken, labels, groups, self.key)


@dataclass
class Placed:
    """The candidates of a segment that can be placed in the scene.

    Attributes:
        indices: ``(n,)`` candidate indices in the segment.
        positions: ``(n, 3)`` goals in the base frame.
        goals: Their goals, for the orientations (:meth:`quaternions`).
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
    positions: FloatArray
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
    def quats(self) -> FloatArray:
        """``(n, 4)`` every goal's orientation (canonical sign)."""
        return self.quaternions(np.arange(len(self.indices)))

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
    positions = placed.positions
    distances = origin_distances(kept.columns, positions, frame2base, base)
    return Placed(
        indices=chosen[rows].astype(np.int64),
        positions=positions,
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


def candidate_groups(
    segment: Segment, placed: Placed, settings: QuerySettings, among: Collection[int] | None = None
) -> list[Group]:
    """The groups of the placed candidates (only those in ``among``, if given), in rank order."""
    rows = placed.rows(among) if among is not None else np.arange(len(placed.indices))
    if len(rows) == 0:
        return []
    taken = np.zeros(len(placed.indices), dtype=bool)
    taken[rows] = True
    key = (settings.group_radius, settings.grouping_angle)
    before = placed.grouped
    if before is not None and before.key == key:
        if np.array_equal(before.taken, taken):
            return list(before.groups)
        fewer = before.without(taken)
        if fewer is not None:
            placed.grouped = fewer
            return list(fewer.groups)
    ranked = rank_order(placed)
    order = ranked[taken[ranked]]
    local = np.full(len(placed.indices), -1, dtype=np.int64)
    local[rows] = np.arange(len(rows))
    labels = np.full(len(placed.indices), -1, dtype=np.int64)
    labels[rows] = group_goals(
        placed.positions[rows],
        placed.quaternions(rows) if settings.grouping_angle is not None else None,
        settings.group_radius,
        settings.grouping_angle,
        local[order],
    )
    # members (rows) of every group, each in rank order: its centre first
    by_group = order[np.argsort(labels[order], kind="stable")]
    starts = np.flatnonzero(np.diff(labels[by_group], prepend=-1))
    weights = group_weights(labels, placed.weights, placed.supports, len(starts))
    lowest = np.minimum.reduceat(placed.variances[by_group], starts)
    lowest = np.where(np.isfinite(lowest), lowest, 0.0)
    doubts = np.logical_and.reduceat(placed.doubtful[by_group], starts)
    # Plain lists and rows: a thousand groups are made from them at Python's speed.
    members = placed.indices[by_group].tolist()
    bounds = [*starts.tolist(), len(by_group)]
    centres = by_group[starts]
    # Positional: binding eight keywords a thousand times costs more than the rest here.
    groups = [
        Group(members[start:end], position, quaternion, segment, variance, weight, distance, doubt)
        for start, end, position, quaternion, variance, weight, distance, doubt in zip(
            bounds[:-1],
            bounds[1:],
            list(placed.positions[centres]),
            list(placed.quaternions(centres)),
            lowest.tolist(),
            weights.tolist(),
            placed.distances[centres].tolist(),
            doubts.tolist(),
            strict=True,
        )
    ]
    placed.grouped = Grouped(taken, labels, groups, key)
    return list(groups)


def proposal_order(groups: Sequence[Group]) -> list[int]:
    """Groups from the most likely: the demonstrations' choice, prior weight, size, variance.

    Asking in order of decreasing probability minimises the expected number of
    yes/no questions; with equal priors that is the largest group first. Ties go to
    the group with the first candidate in the model's order.
    """
    n = len(groups)
    doubtful = np.fromiter((g.doubtful for g in groups), dtype=bool, count=n)
    weight = np.fromiter((g.weight for g in groups), dtype=np.float64, count=n)
    size = np.fromiter((len(g.members) for g in groups), dtype=np.int64, count=n)
    variance = np.fromiter((g.variance for g in groups), dtype=np.float64, count=n)
    first = np.fromiter((min(g.members) for g in groups), dtype=np.int64, count=n)
    # lexsort sorts by the last key first.
    order: list[int] = np.lexsort((first, variance, -size, -weight, doubtful)).tolist()
    return order


def likeliest_as_demonstrated(model: TaskModel) -> dict[int, tuple[list[str], float]]:
    """Per segment with a valid candidate, the one the origin prior puts first in the
    scene of the first demonstration, and its goal's distance to its frame's origin."""
    demo = model.demonstrations[0]
    found = {}
    for k, segment in enumerate(model.segments):
        valid = segment.valid()
        if not valid:
            continue
        poses = demo.segments[k].frame_poses
        frame2base = dict(zip(poses, transforms_from_poses(list(poses.values())), strict=True))
        positions, _, available = project_goals(valid, frame2base, model.base_frame)
        distances = np.where(
            available, origin_distances(valid, positions, frame2base, model.base_frame), np.inf
        )
        best = int(np.argmin(distances))
        found[segment.index] = (list(valid[best].frames), float(distances[best]))
    return found
