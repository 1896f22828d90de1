"""What each kind of answer means for the groups of a question: one handler per answer kind.

A handler only decides; the session applies the decision (eliminates,
records, moves on). Label feedback is ``yes``/``no``; push feedback points
from the proposed goal towards the right one; move feedback gives the right
goal's position. ``skip`` leaves the segment unresolved.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..model import Answer, AnswerKind
from .grouping import Group
from .settings import QuerySettings


@dataclass(frozen=True)
class Keep:
    """The group is right: every other group is eliminated."""

    group: int


@dataclass(frozen=True)
class Reject:
    """These groups are wrong; ``next_group`` is the one to propose next (None: the most likely)."""

    groups: frozenset[int]
    next_group: int | None = None


@dataclass(frozen=True)
class Skip:
    """Leave the segment unresolved; nothing is eliminated."""


@dataclass(frozen=True)
class Refuse:
    """The answer cannot be used: the message says why, and the same question stands."""

    message: str


Decision = Keep | Reject | Skip | Refuse
Handler = Callable[[Answer, Sequence[Group], int, QuerySettings], Decision]


def _yes(
    answer: Answer, groups: Sequence[Group], proposed: int, settings: QuerySettings
) -> Decision:
    return Keep(proposed)


def _no(
    answer: Answer, groups: Sequence[Group], proposed: int, settings: QuerySettings
) -> Decision:
    return Reject(frozenset({proposed}))


def _skip(
    answer: Answer, groups: Sequence[Group], proposed: int, settings: QuerySettings
) -> Decision:
    return Skip()


def _push(
    answer: Answer, groups: Sequence[Group], proposed: int, settings: QuerySettings
) -> Decision:
    """Every group behind the push is wrong; the next proposal is the one most in its direction."""
    direction = np.array(answer.direction or (0.0, 0.0, 0.0))
    largest = float(np.abs(direction).max()) if np.isfinite(direction).all() else 0.0
    if largest > 0.0:
        direction /= largest  # only the direction counts; this keeps huge values finite
    length = float(np.linalg.norm(direction))
    if largest == 0.0 or length < 1e-9:
        return Refuse("a push needs a direction of non-zero length, e.g. push +x or push 0.1 0 0")
    direction /= length
    origin = groups[proposed].position
    ahead = {
        i: float(
            np.dot(g.position - origin, direction) / max(np.linalg.norm(g.position - origin), 1e-12)
        )
        for i, g in enumerate(groups)
        if i != proposed and np.dot(g.position - origin, direction) > 0
    }
    if not ahead:
        return Refuse(
            "no candidate goal lies in the direction pushed; push towards the right goal, or answer no"
        )
    behind = frozenset(range(len(groups))) - set(ahead)
    return Reject(behind, next_group=max(ahead, key=lambda i: ahead[i]))


def _move(
    answer: Answer, groups: Sequence[Group], proposed: int, settings: QuerySettings
) -> Decision:
    """The group nearest to where the teacher moved the arm is right, if it is near enough."""
    target = np.array(answer.position or (np.nan, np.nan, np.nan))
    if not np.isfinite(target).all():
        return Refuse("a move needs a finite position X Y Z in the base frame")
    distances = [float(np.linalg.norm(g.position - target)) for g in groups]
    nearest = int(np.argmin(distances))
    radius = settings.move_radius
    if distances[nearest] > radius:
        names = ", ".join("+".join(f) for f in groups[nearest].frames)
        return Refuse(
            f"no candidate goal within {radius:.3f} m of ({target[0]:.3f} {target[1]:.3f} {target[2]:.3f}); "
            f"the nearest is {distances[nearest]:.3f} m away ({names})"
        )
    return Keep(nearest)


#: One handler per kind of answer.
HANDLERS: dict[AnswerKind, Handler] = {
    "yes": _yes,
    "no": _no,
    "skip": _skip,
    "push": _push,
    "move": _move,
}


def decide(
    answer: Answer, groups: Sequence[Group], proposed: int, settings: QuerySettings
) -> Decision:
    """What ``answer`` to the question about group ``proposed`` means."""
    return HANDLERS[answer.kind](answer, groups, proposed, settings)
