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
    identity_transforms,
    invert_transforms,
    mean_quaternions,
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
    """Every candidate of segment ``k`` (0-based) with its goal, variance and spread.

    For a single frame, the stored and the metric positions of the goal are
    the same. For a pair, the stored x is a proportion of ``|ab|`` and the
    metric x is that proportion times the mean ``|ab|``, so variances stay in
    m². Vectorised over candidates: with 200 frames and pairs, about 20,000.
    """
    n = len(demos)
    count = len(frames)
    demo_segments = [(demo, k) for demo in demos]
    # ee2base (n, 4, 4); frame2base (frames, n, 4, 4)
    ee2base = transforms_from_poses([demo.segments[k].ee_goal for demo in demos])
    frame2base = np.stack([frame_transforms(demo_segments, f, base) for f in frames])
    base2frame = invert_transforms(frame2base.reshape(-1, 4, 4)).reshape(count, n, 4, 4)
    goals = [base2frame @ ee2base]
    lengths = np.zeros((0, n))
    if pairs and count > 1:
        first, second = np.triu_indices(count, k=1)  # the order of itertools.combinations
        pair2base, flat = pair_frames(
            frame2base[first, :, :3, 3].reshape(-1, 3), frame2base[second, :, :3, 3].reshape(-1, 3)
        )
        lengths = flat.reshape(len(first), n)
        goals.append(invert_transforms(pair2base).reshape(len(first), n, 4, 4) @ ee2base)
    # goal_in_candidate (candidates, n, 4, 4)
    goal_in_candidate = np.concatenate(goals)
    flat_positions, flat_quats = pq_from_transforms(goal_in_candidate.reshape(-1, 4, 4))
    positions = flat_positions.reshape(-1, n, 3)
    quats = flat_quats.reshape(-1, n, 4)
    stored, metric = positions.copy(), positions.copy()
    if len(lengths):
        # A pair's x is stored as a proportion of |ab|; its metric x is that times the mean |ab|.
        stored[count:, :, 0] /= np.where(lengths > DEGENERATE_LENGTH, lengths, 1.0)
        metric[count:] = stored[count:]
        metric[count:, :, 0] *= lengths.mean(axis=1)[:, np.newaxis]
    degenerate = np.zeros(len(positions), dtype=bool)
    degenerate[count:] = (lengths < DEGENERATE_LENGTH).any(axis=1)
    mean_q = mean_quaternions(quats)
    variances: list[float | None] = [None] * len(positions)
    spreads: list[float | None] = [None] * len(positions)
    if n > 1:
        centred = metric - metric.mean(axis=1, keepdims=True)
        variances = ((centred**2).sum(axis=(1, 2)) / (n - 1)).tolist()
        unit = quats / np.linalg.norm(quats, axis=2, keepdims=True)
        dots = np.abs(np.einsum("kni,ki->kn", unit, mean_q)).clip(max=1.0)
        spreads = np.sqrt(np.mean((2.0 * np.arccos(dots)) ** 2, axis=1)).tolist()
    centres = stored.mean(axis=1)
    return [
        Draft(
            key,
            pose_from_pq(centres[c], mean_q[c]),
            variances[c],
            spreads[c],
            "degenerate-pair" if degenerate[c] else None,
        )
        for c, key in enumerate(candidate_frames(frames, pairs))
    ]
