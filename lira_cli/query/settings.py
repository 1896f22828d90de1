"""How a query groups goals and how the teacher answers (the flags of ``lira query``)."""

from __future__ import annotations

from dataclasses import dataclass

from ..model import Feedback

#: A move without --move-tolerance must end within this many grouping distances of a goal.
MOVE_FACTOR = 2.0


@dataclass(frozen=True)
class QuerySettings:
    """How goals are grouped and how the teacher answers."""

    grouping_distance: float = 0.04
    grouping_angle: float | None = None
    feedback: Feedback = "label"
    move_tolerance: float | None = None
    #: Ask one rule question for several segments when it lowers the expected questions.
    rules: bool = True

    @property
    def group_radius(self) -> float:
        """How far (m) a group reaches from the goal executed for it: half the grouping distance."""
        return self.grouping_distance / 2.0

    @property
    def move_radius(self) -> float:
        """How close a move must end to a group's goal (default :data:`MOVE_FACTOR` times the
        grouping distance)."""
        return (
            self.move_tolerance
            if self.move_tolerance is not None
            else MOVE_FACTOR * self.grouping_distance
        )
