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
    geodesic_angles,
    pair_frames,
    pq_from_transforms,
)
from ..model import Candidate, Pose, Segment, TaskModel, pose_from_pq, transforms_from_poses
from .priors import (
    FrameColumns,
    group_weights,
    name_rows,
    origin_distances,
    supports,
    weights,
)
from .settings import QuerySettings

BoolArray = npt.NDArray[np.bool_]
IntArray = npt.NDArray[np.int64]


def project_goals(
    candidates: Sequence[Candidate],
    frame2base: dict[str, FloatArray],
    base: str,
    columns: FrameColumns | None = None,
) -> tuple[FloatArray, FloatArray, BoolArray]:
    """Project candidates' relative goals into the base frame with the frames' current poses.

    Args:
        candidates: Candidates of one segment.
        frame2base: Current ``(4, 4)`` pose of every frame present, by name.
        base: The base frame (always present, the identity).
        columns: The candidates' frames as columns, if they were already read.

    Returns:
        ``(positions (n, 3), quaternions (n, 4), available (n,))``; a candidate is
        unavailable when one of its frames is absent, or a pair's two frames
        coincide in this scene. Unavailable rows are NaN.
    """
    n = len(candidates)
    positions = np.full((n, 3), np.nan)
    quats = np.full((n, 4), np.nan)
    available = np.zeros(n, dtype=bool)
    if n == 0:
        return positions, quats, available
    poses = dict(frame2base)
    poses[base] = np.eye(4)
    names = list(poses)
    index = {name: i for i, name in enumerate(names)}
    # frame_poses (frames, 4, 4), one row per frame present; goal_in_frame (n, 4, 4)
    frame_poses = np.stack([poses[name] for name in names])
    goal_in_frame = transforms_from_poses([c.relative_goal for c in candidates])
    c = columns if columns is not None else FrameColumns.of(candidates)
    a, b = name_rows(c.first, index), name_rows(c.last, index)
    single = (c.count == 1) & (a >= 0)
    pair = (c.count == 2) & (a >= 0) & (b >= 0)
    goal2base = np.full((n, 4, 4), np.nan)
    if single.any():
        goal2base[single] = frame_poses[a[single]] @ goal_in_frame[single]
    if pair.any():
        ab = np.stack([a[pair], b[pair]], axis=1)
        pair2base, lengths = pair_frames(frame_poses[ab[:, 0], :3, 3], frame_poses[ab[:, 1], :3, 3])
        # The stored x is a proportion of |ab|: the goal keeps its place along the line.
        local = goal_in_frame[pair].copy()
        local[:, 0, 3] *= lengths
        placed = pair2base @ local
        placed[lengths <= DEGENERATE_LENGTH] = np.nan
        goal2base[pair] = placed
    available = np.isfinite(goal2base).all(axis=(1, 2))
    if available.any():
        p, q = pq_from_transforms(goal2base[available])
        positions[available], quats[available] = p, q
    return positions, quats, available


def group_goals(
    positions: FloatArray,
    quats: FloatArray,
    radius: float,
    angle: float | None = None,
    order: Sequence[int] | None = None,
) -> IntArray:
    """Greedy balls: each group centred on the best ranked goal not yet grouped.

    Args:
        positions: ``(n, 3)`` goals.
        quats: ``(n, 4)`` their orientations.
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
    tree = cKDTree(positions)
    label = 0
    for centre in order if order is not None else range(n):
        if labels[centre] >= 0:
            continue
        near = np.asarray(tree.query_ball_point(positions[centre], radius), dtype=np.int64)
        near = near[labels[near] < 0]
        if angle is not None:
            near = near[geodesic_angles(quats[near], quats[centre]) <= angle / 2.0 + 1e-12]
        labels[near] = label
        labels[centre] = label
        label += 1
    return labels


@dataclass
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
        quats: ``(n, 4)`` goal orientations.
        weights: ``(n,)`` prior weights.
        distances: ``(n,)`` goal distance to the nearest origin of the candidate's frames.
        doubtful: ``(n,)`` ruled out by the variance test only, and kept to confirm.
        supports: ``(n,)`` one number per set of moving frames a candidate depends on.
        variances: ``(n,)`` their variances (inf with one demonstration).
        order: Rows from the best ranked, once :func:`rank_order` has been asked.
        grouped: The last grouping :func:`candidate_groups` made of these candidates.
    """

    indices: IntArray
    positions: FloatArray
    quats: FloatArray
    weights: FloatArray
    distances: FloatArray
    doubtful: BoolArray
    supports: IntArray
    variances: FloatArray
    order: IntArray | None = None
    grouped: Grouped | None = None

    def rows(self, candidates: Collection[int]) -> IntArray:
        """Rows of these candidate indices."""
        wanted = np.fromiter(candidates, dtype=np.int64)
        return np.flatnonzero(np.isin(self.indices, wanted)).astype(np.int64)


def place_candidates(
    segment: Segment,
    frame2base: dict[str, FloatArray],
    base: str,
    source: str,
    previous: Collection[str] = (),
    doubtful: Collection[int] = (),
    static: Collection[str] = (),
) -> Placed:
    """The valid candidates of a segment (and the ``doubtful`` ones) placed in a scene.

    Args:
        segment: The segment.
        frame2base: ``(4, 4)`` poses of the frames that are free in the scene.
        base: The base frame.
        source: The scene, for messages.
        previous: Frames of the previous grasp or release (temporal prior).
        doubtful: Indices of candidates ruled out by variance alone, to confirm.
        static: Frames that stay put (pairs with them weigh less).

    Raises:
        SceneError: No valid candidate is left, or none can be placed in this scene.
    """
    valid = [i for i, c in enumerate(segment.candidates) if c.status == "valid"]
    if not valid:
        msg = (
            f"{source}: segment {segment.index} has no valid candidate left in the task "
            "(every one was eliminated); learn the task again"
        )
        raise SceneError(msg)
    is_valid = set(valid)
    chosen = valid + [i for i in doubtful if i not in is_valid]
    candidates = [segment.candidates[i] for i in chosen]
    columns = FrameColumns.of(candidates)
    positions, quats, available = project_goals(candidates, frame2base, base, columns)
    if not available[: len(valid)].any():
        missing = sorted(
            {
                f
                for c in candidates[: len(valid)]
                for f in c.frames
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
    kept = [candidates[r] for r in rows]
    kept_columns = columns.take(rows)
    distances = origin_distances(kept_columns, positions[rows], frame2base, base)
    return Placed(
        indices=np.array(chosen, dtype=np.int64)[rows],
        positions=positions[rows],
        quats=quats[rows],
        weights=weights(kept_columns, distances, previous, static),
        distances=distances,
        doubtful=rows >= len(valid),
        supports=supports(kept_columns, static),
        variances=np.array([np.inf if c.variance is None else c.variance for c in kept]),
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
        placed.quats[rows],
        settings.group_radius,
        settings.grouping_angle,
        local[order].tolist(),
    )
    # members (rows) of every group, each in rank order: its centre first
    by_group = order[np.argsort(labels[order], kind="stable")]
    starts = np.flatnonzero(np.diff(labels[by_group], prepend=-1))
    weights = group_weights(labels, placed.weights, placed.supports, len(starts))
    lowest = np.minimum.reduceat(placed.variances[by_group], starts)
    lowest = np.where(np.isfinite(lowest), lowest, 0.0)
    doubtful = np.logical_and.reduceat(placed.doubtful[by_group], starts)
    centres = by_group[starts]
    groups = []
    for label, members in enumerate(np.split(placed.indices[by_group], starts[1:])):
        centre = int(centres[label])
        groups.append(
            Group(
                members=members.tolist(),
                position=placed.positions[centre],
                quaternion=placed.quats[centre],
                segment=segment,
                variance=float(lowest[label]),
                weight=float(weights[label]),
                origin_distance=float(placed.distances[centre]),
                doubtful=bool(doubtful[label]),
            )
        )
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
