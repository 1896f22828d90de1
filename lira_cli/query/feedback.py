"""What each kind of answer means for the candidates in question: one handler per answer kind.

A handler only decides; the question applies the decision. What each answer
means:

- ``yes``: the goal executed is right (within the teacher's tolerance). Every
  candidate whose goal lies farther than the grouping distance D from it is
  eliminated; candidates within D stay valid, since the teacher cannot tell
  them apart here.
- ``no``: the goal executed is wrong: every member of the proposed group
  (all within D/2 of it) is eliminated.
- ``push DIRECTION``: the right goal lies that way from the goal executed:
  every candidate whose goal is not ahead of it (behind the plane through it,
  across the direction) is eliminated, and the group of the candidate most in
  the direction (the nearest one among equally aligned) is proposed next.
- ``move POSITION``: the right goal is there: the candidate goal nearest to
  the position, if within the move tolerance, is executed as a "yes".
- ``skip``: the segment stays unresolved; nothing is eliminated.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..geometry.transforms import FloatArray
from ..model import Answer, AnswerKind
from .groups import Group
from .settings import QuerySettings

#: Cosines closer than this count as one line when a push chooses the next group.
SAME_LINE = 1e-3


@dataclass(frozen=True)
class Keep:
    """The goal of ``candidate`` is right: it is executed."""

    candidate: int


@dataclass(frozen=True)
class Reject:
    """These candidates are wrong; the group of ``next_candidate`` is proposed next (None: the most likely)."""

    candidates: frozenset[int]
    next_candidate: int | None = None


@dataclass(frozen=True)
class Skip:
    """Leave the segment unresolved; nothing is eliminated."""


@dataclass(frozen=True)
class Refuse:
    """The answer cannot be used: the message says why, and the same question stands."""

    message: str


@dataclass(frozen=True)
class Situation:
    """What an answer is about.

    Attributes:
        groups: The groups in question.
        proposed: Index of the proposed group.
        candidates: ``(n,)`` indices of every candidate in question.
        positions: ``(n, 3)`` their goals.
        settings: Grouping distance and move tolerance.
    """

    groups: Sequence[Group]
    proposed: int
    candidates: Sequence[int]
    positions: FloatArray
    settings: QuerySettings


Decision = Keep | Reject | Skip | Refuse
Handler = Callable[[Answer, Situation], Decision]


def _yes(answer: Answer, s: Situation) -> Decision:
    return Keep(s.groups[s.proposed].centre)


def _no(answer: Answer, s: Situation) -> Decision:
    return Reject(frozenset(s.groups[s.proposed].members))


def _skip(answer: Answer, s: Situation) -> Decision:
    return Skip()


def _push(answer: Answer, s: Situation) -> Decision:
    """Every candidate not ahead of the goal executed is wrong."""
    direction = np.array(answer.direction or (0.0, 0.0, 0.0))
    largest = float(np.abs(direction).max()) if np.isfinite(direction).all() else 0.0
    if largest > 0.0:
        direction /= largest  # only the direction counts; this keeps huge values finite
    length = float(np.linalg.norm(direction))
    if largest == 0.0 or length < 1e-9:
        return Refuse("a push needs a direction of non-zero length, e.g. push +x or push 0.1 0 0")
    direction /= length
    offsets = s.positions - s.groups[s.proposed].position
    along = offsets @ direction
    distances = np.linalg.norm(offsets, axis=1)
    ahead = along > 1e-9 * np.maximum(distances, 1.0)
    if not ahead.any():
        return Refuse(
            "no candidate goal lies in the direction pushed; push towards the right goal, or answer no"
        )
    cosines = np.where(ahead, along / np.maximum(distances, 1e-12), -np.inf)
    aligned = np.flatnonzero(cosines >= cosines.max() - SAME_LINE)
    nearest = int(aligned[np.argmin(distances[aligned])])
    behind = frozenset(int(c) for c, a in zip(s.candidates, ahead, strict=True) if not a)
    return Reject(behind, next_candidate=int(s.candidates[nearest]))


def _move(answer: Answer, s: Situation) -> Decision:
    """The candidate goal nearest to where the teacher moved the arm is right, if near enough."""
    target = np.array(answer.position or (np.nan, np.nan, np.nan))
    if not np.isfinite(target).all():
        return Refuse("a move needs a finite position X Y Z in the base frame")
    distances = np.linalg.norm(s.positions - target, axis=1)
    nearest = int(np.argmin(distances))
    radius = s.settings.move_radius
    if distances[nearest] > radius:
        group = next(g for g in s.groups if int(s.candidates[nearest]) in g.members)
        names = ", ".join("+".join(f) for f in group.frames)
        return Refuse(
            f"no candidate goal within {radius:.3f} m of ({target[0]:.3f} {target[1]:.3f} {target[2]:.3f}); "
            f"the nearest is {distances[nearest]:.3f} m away ({names})"
        )
    return Keep(int(s.candidates[nearest]))


#: One handler per kind of answer.
HANDLERS: dict[AnswerKind, Handler] = {
    "yes": _yes,
    "no": _no,
    "skip": _skip,
    "push": _push,
    "move": _move,
}


def decide(answer: Answer, situation: Situation) -> Decision:
    """What ``answer`` to the question about the proposed group means."""
    return HANDLERS[answer.kind](answer, situation)
