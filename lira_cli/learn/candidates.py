"""Candidates of a segment: its goal expressed in every frame and pair of frames (section 3, Appendix A).

A candidate's relative goal is the segment's end-effector goal in its
frame, averaged over demonstrations; its variance (C.1) is the trace of the
sample covariance of those goals. Nothing here decides which candidate is
right: priors and ranking mark :class:`Draft` rows with a reason.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from itertools import combinations

import numpy as np

from ..geometry.transforms import (
    DEGENERATE_LENGTH,
    FloatArray,
    geodesic_angles,
    identity_transforms,
    invert_transforms,
    mean_quaternion,
    pair_frames,
    pq_from_transforms,
)
from ..model import Demonstration, Pose, Reason, pose_from_pq, transforms_from_poses


def candidate_frames(frames: Sequence[str], pairs: bool) -> list[tuple[str, ...]]:
    """Every candidate's frames in model order: singles, then pairs."""
    singles = [(f,) for f in frames]
    return singles + (list(combinations(frames, 2)) if pairs else [])


def frame_transforms(
    demo_segments: Sequence[tuple[Demonstration, int]], frame: str, base: str
) -> FloatArray:
    """``(n_demos, 4, 4)`` pose of ``frame`` in the base at the end of a segment of each demonstration."""
    if frame == base:
        return identity_transforms(len(demo_segments))
    return transforms_from_poses([demo.segments[k].frame_poses[frame] for demo, k in demo_segments])


def relative_goals(
    ee2base: FloatArray, frames: tuple[str, ...], frame2base: dict[str, FloatArray]
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray | None]:
    """Goals in a candidate's frame, one row per demonstration.

    For a single frame, stored and metric positions are the same. For a pair,
    the stored x is a proportion of ``|ab|`` and the metric x is that
    proportion times the mean ``|ab|`` (so variances stay in m²).

    Returns:
        ``(stored_positions, metric_positions, quaternions, lengths)`` where
        ``lengths`` is None for a single frame.
    """
    if len(frames) == 1:
        goal_in_frame = invert_transforms(frame2base[frames[0]]) @ ee2base
        positions, quats = pq_from_transforms(goal_in_frame)
        return positions, positions, quats, None
    pair2base, lengths = pair_frames(
        frame2base[frames[0]][:, :3, 3], frame2base[frames[1]][:, :3, 3]
    )
    goal_in_pair = invert_transforms(pair2base) @ ee2base
    positions, quats = pq_from_transforms(goal_in_pair)
    stored = positions.copy()
    stored[:, 0] /= np.where(lengths > DEGENERATE_LENGTH, lengths, 1.0)
    metric = stored.copy()
    metric[:, 0] *= lengths.mean()
    return stored, metric, quats, lengths


@dataclass
class Draft:
    """A candidate while it is being learned.

    Attributes:
        frames: One frame, or two for a pair.
        goal: Mean relative goal.
        variance: Inter-demonstration variance (m²), None with one demonstration.
        spread: RMS geodesic angle about the mean orientation (rad), None likewise.
        reason: Why it is eliminated, None while it is valid.
    """

    frames: tuple[str, ...]
    goal: Pose
    variance: float | None
    spread: float | None
    reason: Reason | None = None


def draft_candidates(
    demos: Sequence[Demonstration], k: int, frames: Sequence[str], base: str, pairs: bool
) -> list[Draft]:
    """Every candidate of segment ``k`` (0-based) with its goal, variance and spread."""
    demo_segments = [(demo, k) for demo in demos]
    ee2base = transforms_from_poses([demo.segments[k].ee_goal for demo in demos])
    frame2base = {f: frame_transforms(demo_segments, f, base) for f in frames}
    row = []
    for key in candidate_frames(frames, pairs):
        stored, metric, quats, lengths = relative_goals(ee2base, key, frame2base)
        reason: Reason | None = None
        if lengths is not None and (lengths < DEGENERATE_LENGTH).any():
            reason = "degenerate-pair"
        variance = spread = None
        if len(demos) > 1:
            variance = float(np.trace(np.cov(metric, rowvar=False)))
            mean_q = mean_quaternion(quats)
            spread = float(np.sqrt(np.mean(geodesic_angles(quats, mean_q) ** 2)))
        goal = pose_from_pq(stored.mean(axis=0), mean_quaternion(quats))
        row.append(Draft(key, goal, variance, spread, reason))
    return row
