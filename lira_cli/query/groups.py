"""What grouping makes of a segment's placed candidates: :class:`Group` (candidates whose
goals coincide, around one of them) and :class:`Grouped` (a grouping of some of them), apart
from how they are made (:mod:`.grouping`) so that :mod:`.placing` may keep one."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..arrays import BoolArray, IntArray, distinct
from ..geometry.transforms import FloatArray
from ..model import Pose, Segment, pose_from_pq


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
        gone = distinct(self.labels[self.taken & ~taken])
        if np.isin(self.labels[taken], gone).any():
            return None
        keep = np.ones(len(self.groups), dtype=bool)
        keep[gone] = False
        renumber = np.cumsum(keep) - 1
        labels = np.where(taken, renumber[np.maximum(self.labels, 0)], -1)
        groups = [g for g, kept in zip(self.groups, keep.tolist(), strict=True) if kept]
        return Grouped(taken, labels, groups, self.key)


__all__ = ["Group", "Grouped"]
