"""Priors that eliminate candidates before ranking (C.2), and what the teacher ruled out before.

The manipulation prior: a frame carried through segment k (it moved rigidly
with the closed gripper) is not that segment's goal, and the grasp ending
segment k-1 is the grasp of one of the carried frames.
"""

from __future__ import annotations

from collections.abc import Sequence

from ..model import Demonstration, Prior, Segment
from .candidates import Draft


def manipulation_prior(
    demos: Sequence[Demonstration], drafts: list[list[Draft]]
) -> list[list[Prior]]:
    """Mark candidates the manipulation prior rules out; the priors that fired, per segment."""
    priors: list[list[Prior]] = [[] for _ in drafts]
    for k in range(len(drafts)):
        carried = sorted(set.intersection(*(set(d.segments[k].manipulated) for d in demos)))
        if not carried:
            continue
        priors[k].append(
            Prior(
                name="manipulated",
                frames=carried,
                detail=f"{', '.join(carried)} moved with the closed gripper throughout the segment",
            )
        )
        for draft in drafts[k]:
            if draft.reason is None and set(draft.frames) & set(carried):
                draft.reason = "manipulated"
        if k > 0 and demos[0].segments[k - 1].action_at_end == "grasp":
            priors[k - 1].append(
                Prior(
                    name="manipulation-prior",
                    frames=carried,
                    detail=f"the grasp is of {', '.join(carried)}, carried in segment {k + 1}",
                )
            )
            for draft in drafts[k - 1]:
                if draft.reason is None and not (
                    len(draft.frames) == 1 and draft.frames[0] in carried
                ):
                    draft.reason = "manipulation-prior"
    return priors


def earlier_feedback(previous: Sequence[Segment], drafts: list[list[Draft]]) -> None:
    """What the teacher ruled out in the task being extended stays ruled out."""
    taught = {
        (seg.index, tuple(c.frames))
        for seg in previous
        for c in seg.candidates
        if c.reason == "feedback"
    }
    for k, row in enumerate(drafts):
        for draft in row:
            if (k + 1, draft.frames) in taught:
                draft.reason = "feedback"
