"""Candidates projected into the scene and grouped where their goals coincide (C.3).

Arrays in, arrays out: positions ``(n, 3)`` and quaternions ``(n, 4)`` in
the base frame, one row per candidate.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from ..errors import SceneError
from ..geometry.transforms import (
    DEGENERATE_LENGTH,
    FloatArray,
    mean_quaternion,
    pair_frames,
    pq_from_transforms,
)
from ..model import Candidate, Pose, Segment, pose_from_pq, transforms_from_poses
from .settings import QuerySettings

BoolArray = npt.NDArray[np.bool_]


def project_goals(
    candidates: Sequence[Candidate], frame2base: dict[str, FloatArray], base: str
) -> tuple[FloatArray, FloatArray, BoolArray]:
    """Project candidates' relative goals into the base frame with the frames' current poses.

    Args:
        candidates: Candidates of one segment.
        frame2base: Current ``(4, 4)`` pose of every frame present, by name.
        base: The base frame (always present, the identity).

    Returns:
        ``(positions (n, 3), quaternions (n, 4), available (n,))``; a candidate is
        unavailable when one of its frames is absent, or a pair's two frames
        coincide in this scene. Unavailable rows are NaN.
    """
    n = len(candidates)
    positions = np.full((n, 3), np.nan)
    quats = np.full((n, 4), np.nan)
    available = np.zeros(n, dtype=bool)
    poses = dict(frame2base)
    poses[base] = np.eye(4)
    goals = (
        transforms_from_poses([c.relative_goal for c in candidates]) if n else np.zeros((0, 4, 4))
    )
    for i, candidate in enumerate(candidates):
        if not all(f in poses for f in candidate.frames):
            continue
        if len(candidate.frames) == 1:
            goal2base = poses[candidate.frames[0]] @ goals[i]
        else:
            a, b = (poses[f][:3, 3][np.newaxis] for f in candidate.frames)
            pair2base, lengths = pair_frames(a, b)
            if lengths[0] <= DEGENERATE_LENGTH:
                continue
            # The stored x is a proportion of |ab|: the goal keeps its place along the line.
            local = goals[i].copy()
            local[0, 3] *= lengths[0]
            goal2base = pair2base[0] @ local
        p, q = pq_from_transforms(goal2base[np.newaxis])
        positions[i], quats[i], available[i] = p[0], q[0], True
    return positions, quats, available


def group_goals(
    positions: FloatArray, quats: FloatArray, distance: float, angle: float | None = None
) -> npt.NDArray[np.int64]:
    """Connected components of goals closer than ``distance`` (and ``angle`` rad, if given).

    Returns:
        ``(n,)`` group labels, numbered in order of first appearance.
    """
    n = len(positions)
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    gaps = np.linalg.norm(positions[:, np.newaxis] - positions[np.newaxis], axis=2)
    close = gaps < distance
    if angle is not None:
        dots = np.abs(quats @ quats.T).clip(max=1.0)
        close &= 2.0 * np.arccos(dots) < angle
    _, labels = connected_components(csr_matrix(close), directed=False)
    # Renumber by first member so group order follows model order.
    order = {label: i for i, label in enumerate(dict.fromkeys(labels.tolist()))}
    return np.array([order[label] for label in labels.tolist()], dtype=np.int64)


@dataclass
class Group:
    """Candidates whose goals coincide in the scene.

    Attributes:
        members: Indices of the candidates in their segment.
        goal: The goal executed for the group, in the base frame.
        frames: Each member's frame names.
        variance: The lowest variance among the members (0 with one demonstration).
    """

    members: list[int]
    goal: Pose
    frames: list[list[str]]
    variance: float

    @property
    def position(self) -> FloatArray:
        """The group's goal position."""
        return np.array(self.goal.position)


def candidate_groups(
    segment: Segment,
    frame2base: dict[str, FloatArray],
    base: str,
    settings: QuerySettings,
    source: str,
) -> list[Group]:
    """The groups of a segment's valid candidates in a scene.

    Args:
        segment: The segment.
        frame2base: ``(4, 4)`` poses of the frames that are free in the scene.
        base: The base frame.
        settings: Grouping distance and angle.
        source: The scene, for messages.

    Raises:
        SceneError: No valid candidate is left, or none can be placed in this scene.
    """
    valid = [i for i, c in enumerate(segment.candidates) if c.status == "valid"]
    candidates = [segment.candidates[i] for i in valid]
    if not candidates:
        msg = (
            f"{source}: segment {segment.index} has no valid candidate left in the task "
            "(every one was eliminated); learn the task again"
        )
        raise SceneError(msg)
    positions, quats, available = project_goals(candidates, frame2base, base)
    if not available.any():
        missing = sorted(
            {f for c in candidates for f in c.frames if f not in frame2base and f != base}
        )
        why = (
            f"they need {', '.join(missing)}, which the scene does not have (or which is in the gripper)"
            if missing
            else "their pairs of frames coincide in this scene"
        )
        msg = f"{source}: segment {segment.index} has no valid candidate in this scene: {why}"
        raise SceneError(msg)
    rows = np.flatnonzero(available)
    labels = group_goals(
        positions[rows], quats[rows], settings.grouping_distance, settings.grouping_angle
    )
    groups = []
    for label in range(int(labels.max()) + 1):
        members = rows[labels == label]
        chosen = [candidates[m] for m in members]
        variances = [c.variance for c in chosen if c.variance is not None]
        groups.append(
            Group(
                members=[valid[m] for m in members],
                goal=pose_from_pq(positions[members].mean(axis=0), mean_quaternion(quats[members])),
                frames=[list(c.frames) for c in chosen],
                variance=min(variances) if variances else 0.0,
            )
        )
    return groups


def proposal_order(groups: Sequence[Group]) -> list[int]:
    """Groups from the most likely: largest, then lower variance, then model order."""
    return sorted(
        range(len(groups)),
        key=lambda g: (-len(groups[g].members), groups[g].variance, min(groups[g].members)),
    )
