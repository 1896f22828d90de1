"""Candidates placed in the scene, grouped where their goals coincide (C.3).

A group is built around one member's goal, the best ranked candidate not yet
grouped, as a ball of radius D/2 (half the grouping distance): every member
lies within D/2 of the goal executed for the group, so the group's diameter
is at most D as the paper asks, and a "yes" never executes a goal more than
D/2 from the candidate the teacher meant. The goal executed is exactly the
centre's goal, never an average that no candidate predicts.

Arrays in, arrays out: the goals placed by :mod:`.placing`, one row per candidate.
"""

from __future__ import annotations

from collections.abc import Collection, Sequence

import numpy as np
from scipy.spatial import cKDTree

from ..arrays import IntArray
from ..geometry.transforms import FloatArray, geodesic_angles
from ..model import Segment, TaskModel, transforms_from_poses
from .groups import Group, Grouped
from .placing import Placed, place_goals, rank_order
from .priors import group_weights, origin_distances
from .settings import QuerySettings
from .table import CandidateTable

#: At most this many would-be centres of groups are looked up at once.
BATCH = 256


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
        table = CandidateTable.of(valid)
        goals = place_goals(table, frame2base, model.base_frame)
        distances = np.where(
            goals.available,
            origin_distances(table.columns, goals.positions, frame2base, model.base_frame),
            np.inf,
        )
        best = int(np.argmin(distances))
        found[segment.index] = (list(valid[best].frames), float(distances[best]))
    return found
