"""What the demonstrations cannot tell, said before the first question.

- Frames that stayed together (one on the other, in the same relative pose)
  at every segment end of every demonstration can never be told apart by
  the demonstrations: the teacher will be asked, in every scene where they
  part. Moving one away from the other in one more demonstration settles it.
- Demonstrations of different tasks agree on no frame: some segment's lowest
  variance is far above what a teacher's placing error gives. Learning
  refuses them rather than keep the candidate least bad.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..geometry.transforms import invert_transforms
from ..model import Demonstration, Segment, transforms_from_poses

#: Frames closer than this (m) across, one above the other, may be one on the other.
ON_TOP = 0.05
#: Their relative pose changes less than this (m) when they stay together.
TOGETHER = 0.005
#: ... and less than this (m) when they are one rigid body (two TF frames of one sensor, one
#: link): no motion-capture system or tag tracker gives two objects this steady.
RIGID = 1e-6
#: A segment's lowest variance above this (m²), 5 cm RMS along each axis, means disagreement.
DISAGREEMENT = 3 * 0.05**2


def never_separated(
    demos: Sequence[Demonstration], segments: Sequence[Segment]
) -> list[tuple[str, str, float, bool]]:
    """Pairs of frames that stayed one on the other throughout every demonstration.

    Only frames both valid in some segment matter. Returns ``(lower, upper,
    height, rigid)`` with the height (m) of the upper frame above the lower one, and
    whether they are rigidly attached (their relative pose changed by less than
    :data:`RIGID`).
    """
    valid = {f for s in segments for c in s.valid() if len(c.frames) == 1 for f in c.frames}
    ends = [seg.frame_poses for demo in demos for seg in demo.segments]
    names = sorted(
        n
        for n in demos[0].segments[0].frame_poses
        if n in valid and all(n in poses for poses in ends)
    )
    if len(names) < 2:
        return []
    # frame2base (frames, ends, 4, 4); every pair (a, b) of frames at once, as combinations gives them
    frame2base = np.stack([transforms_from_poses([poses[n] for poses in ends]) for n in names])
    base2frame = invert_transforms(frame2base.reshape(-1, 4, 4)).reshape(frame2base.shape)
    first, second = np.triu_indices(len(names), k=1)
    b_in_a = (base2frame[first] @ frame2base[second])[:, :, :3, 3]
    drift = np.linalg.norm(b_in_a - b_in_a[:, :1], axis=2).max(axis=1)
    across = np.linalg.norm(frame2base[second, :, :2, 3] - frame2base[first, :, :2, 3], axis=2).max(
        axis=1
    )
    heights = (frame2base[second, :, 2, 3] - frame2base[first, :, 2, 3]).mean(axis=1)
    found = []
    for pair in np.flatnonzero((drift < TOGETHER) & (across < ON_TOP)).tolist():
        a, b, height = names[first[pair]], names[second[pair]], float(heights[pair])
        lower, upper = (a, b) if height >= 0 else (b, a)
        found.append((lower, upper, abs(height), bool(drift[pair] < RIGID)))
    return found


def never_separated_warnings(
    demos: Sequence[Demonstration], segments: Sequence[Segment]
) -> list[str]:
    """One sentence per pair of frames the demonstrations never separated: how to part
    them, or, for frames rigidly attached to each other, that they are one."""
    return [
        f"frames {lower} and {upper} are rigidly attached (their relative pose never changed "
        f"by a micrometre: one body, or one sensor's frames): their goals are one goal, and "
        f"no demonstration can tell them apart; a question names them together"
        if rigid
        else f"frames {lower} and {upper} never separated ({upper} stays {height:.2f} m above "
        f"{lower} in every demonstration): their goals cannot be told apart; move {upper} "
        f"away from {lower} in the next demonstration"
        for lower, upper, height, rigid in never_separated(demos, segments)
    ]


def disagreements(segments: Sequence[Segment], n_demos: int) -> list[str]:
    """Segments whose best candidate still varies far more than a teacher's placing error."""
    if n_demos < 2:
        return []
    lines = []
    for segment in segments:
        ranked = [
            c
            for c in segment.candidates
            if c.reason in (None, "variance") and c.variance is not None
        ]
        if not ranked:
            continue
        best = min(ranked, key=lambda c: c.variance or 0.0)
        assert best.variance is not None
        if best.variance > DISAGREEMENT:
            lines.append(
                f"segment {segment.index} ({segment.action_at_end}): the lowest variance, "
                f"{'+'.join(best.frames)}'s, is {best.variance:.4f} m² "
                f"({100 * np.sqrt(best.variance / 3):.0f} cm RMS along each axis)"
            )
    return lines
