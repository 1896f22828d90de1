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
class AskRule:
    """One question for several segments: is the goal one relation names right in each?

    A yes settles every segment listed, each as if answered yes; a no settles none, and
    the segments are asked one by one. A push or a move answers :attr:`first`, the question
    of the first segment, as it would answer that question alone.
    """

    #: ``released-on``, ``grasped``, ``last-moved``, ``next-grasped`` or ``frame:NAME``.
    relation: str
    #: What the relation says ("the goal on the object each released object was put on ...").
    description: str
    segments: list[int]
    #: Per segment, the candidate the relation names.
    frames: list[list[str]]
    #: Per segment, the goal a yes executes (in the scene as it will be then).
    goals: list[Pose]
    #: Per segment, the candidates of the group of that goal.
    groups: list[list[list[str]]]
    #: The whole question ("segments 2, 4 and 6: ...: box_2, box_4, box_6. Is that right for all three?").
    question: str
    #: Why it is asked: what a yes saves, and how likely the priors make it.
    reason: str
    feedback: Feedback
    first: Ask


@dataclass(frozen=True)
class Resolved:
    """A segment's goal is settled (``group`` None when the teacher skipped it)."""

    segment: int
    group: list[list[str]] | None
    goal: Pose | None
    asked: bool
    #: The id of the confirmed rule that settled it, if one did.
    rule: int | None = None


@dataclass(frozen=True)
class Invalid:
    """An answer that could not be used; the same question stands."""

    message: str


@dataclass(frozen=True)
class Done:
    """Every segment has been handled."""

    questions: int


Event = Ask | AskRule | Resolved | Invalid | Done
