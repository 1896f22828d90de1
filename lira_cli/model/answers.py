"""The teacher's answers and the feedback modes: what each is called and what each mode offers.

Written once here, beside the answer kinds (:mod:`.kinds`); the session, the
front ends, the help texts and the simulated teacher read it. Costs nothing to
import (the CLI's help uses it).

What a mode means: ``--feedback`` says how the teacher is asked to answer
and which correction the robot waits for, and it is recorded in the history.
A mode *offers* ``yes`` and its correction (label: ``no``; push: a
direction; move: a position), and ``skip``; every other answer kind is
*accepted* as well, with its own meaning, since each one states a fact about
the goal (a push is a fine answer to a label question).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import get_args

from .kinds import AnswerKind, Feedback


@dataclass(frozen=True)
class Word:
    """One thing the teacher can say.

    Attributes:
        name: The answer kind (or ``quit``, ``help``), as the JSON-lines protocol spells it.
        typed: What the text prompt takes for it (the first is shown in the prompt).
        usage: How it is typed, with its arguments.
        meaning: What it says.
    """

    name: str
    typed: tuple[str, ...]
    usage: str
    meaning: str


@dataclass(frozen=True)
class Mode:
    """A feedback mode: the correction it asks for, and how the help describes it."""

    correction: AnswerKind
    described: str


@dataclass(frozen=True)
class Vocabulary:
    """Every answer the teacher can give, and the feedback modes."""

    words: tuple[Word, ...]
    modes: dict[Feedback, Mode]

    def names(self, *, answers_only: bool = False, protocol: bool = False) -> list[str]:
        """The names of the words (``answers_only``: the answer kinds; ``protocol``: what a
        JSON-lines answer may say)."""
        kinds = set(get_args(AnswerKind))
        return [
            w.name
            for w in self.words
            if (w.name in kinds or not answers_only) and (not protocol or w.name != "help")
        ]

    def prompt_choices(self) -> str:
        """``y/n/push/move/skip/quit/help``."""
        return "/".join(w.typed[0] for w in self.words)

    def typed_list(self) -> str:
        """``y, n, push, move, skip, quit``."""
        return ", ".join(w.typed[0] for w in self.words if w.name != "help")

    def help_text(self) -> str:
        """The text prompt's list of answers."""
        lines = ["answers:"]
        lines += [f"  {w.usage:<16}  {w.meaning}" for w in self.words]
        return "\n".join(lines)

    def offered(self, mode: Feedback) -> tuple[AnswerKind, ...]:
        """The answers a mode asks for: yes, its correction, and skip."""
        return ("yes", self.modes[mode].correction, "skip")

    def offered_text(self, mode: Feedback) -> str:
        """How the help describes a mode: ``yes/no``, ``a direction``."""
        return self.modes[mode].described

    def accepts(self, mode: Feedback, kind: AnswerKind) -> bool:
        """Whether an answer of ``kind`` is taken in ``mode``: every kind is (see the module)."""
        return kind in self.offered(mode) or kind in get_args(AnswerKind)

    def correction(self, mode: Feedback) -> AnswerKind:
        """How a teacher in ``mode`` says that the proposed goal is wrong."""
        return self.modes[mode].correction


ANSWERS = Vocabulary(
    words=(
        Word("yes", ("y", "yes"), "y, yes", "the proposed goal is right"),
        Word("no", ("n", "no"), "n, no", "it is wrong: propose another"),
        Word(
            "push",
            ("push",),
            "push DX DY DZ",
            "it is wrong, the right goal lies that way (base frame); or push +x, -x, +y, -y, +z, -z",
        ),
        Word("move", ("move",), "move X Y Z", "the right goal is there (base frame, metres)"),
        Word(
            "skip",
            ("skip",),
            "skip",
            "leave this segment unresolved (nothing is learned from it)",
        ),
        Word(
            "quit",
            ("quit", "q"),
            "quit",
            "stop; what was resolved is written, and the same query resumes after it",
        ),
        Word("help", ("help", "?"), "help", "this list"),
    ),
    modes={
        "label": Mode("no", "yes/no"),
        "push": Mode("push", "a direction"),
        "move": Mode("move", "a position"),
    },
)

__all__ = ["ANSWERS", "Mode", "Vocabulary", "Word"]
