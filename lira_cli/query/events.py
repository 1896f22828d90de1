"""What a query session says: a question, a resolved segment, a refused answer, the end."""

from __future__ import annotations

from dataclasses import dataclass

from ..model import Feedback, Pose


@dataclass(frozen=True)
class Ask:
    """A question: is the proposed group's goal the right one?"""

    segment: int
    action: str
    goal: Pose
    group: list[list[str]]
    groups_left: int
    feedback: Feedback
    #: Why this group is proposed ("proposed first: its goal is 2 cm from box3's origin").
    reason: str = ""


@dataclass(frozen=True)
class Resolved:
    """A segment's goal is settled (``group`` None when the teacher skipped it)."""

    segment: int
    group: list[list[str]] | None
    goal: Pose | None
    asked: bool


@dataclass(frozen=True)
class Invalid:
    """An answer that could not be used; the same question stands."""

    message: str


@dataclass(frozen=True)
class Done:
    """Every segment has been handled."""

    questions: int


Event = Ask | Resolved | Invalid | Done
