"""The teacher's answers as typed at the prompt or sent as JSON lines, read into :class:`Answer`.

The words are :data:`~lira_cli.model.answers.ANSWERS`; this module only reads them.
"""

from __future__ import annotations

import math

from ..model import Answer
from ..model.answers import ANSWERS
from ..query import Invalid
from ..query.answers import parse_answer_line


class Quit:
    """The teacher asked to stop (or the input ended)."""


QUIT = Quit()
Parsed = Answer | Quit | str  # an answer, the request to stop, or a hint about what was wrong

_AXES = {
    "+x": (1.0, 0.0, 0.0),
    "-x": (-1.0, 0.0, 0.0),
    "+y": (0.0, 1.0, 0.0),
    "-y": (0.0, -1.0, 0.0),
    "+z": (0.0, 0.0, 1.0),
    "-z": (0.0, 0.0, -1.0),
}

TEXT_HELP = ANSWERS.help_text()
#: What a word typed alone means, by what is typed.
_TYPED = {typed: word.name for word in ANSWERS.words for typed in word.typed}


def _vector(words: list[str], what: str) -> tuple[float, float, float] | str:
    if len(words) != 3:
        return f"{what} needs three numbers X Y Z"
    try:
        values = tuple(float(w) for w in words)
    except ValueError:
        return f"{what} needs three numbers X Y Z, got {' '.join(words)!r}"
    if not all(math.isfinite(v) for v in values):
        return f"{what} needs finite numbers, got {' '.join(words)!r}"
    return values[0], values[1], values[2]


def _push(words: list[str]) -> Parsed:
    if len(words) == 1 and words[0].lower() in _AXES:
        return Answer(kind="push", direction=_AXES[words[0].lower()])
    vector = _vector(words, "push")
    if isinstance(vector, str):
        return vector + " (or +x, -x, +y, -y, +z, -z)"
    if math.hypot(*vector) == 0.0:
        return "push needs a direction of non-zero length"
    return Answer(kind="push", direction=vector)


def parse_text_answer(line: str) -> Parsed:
    """An answer typed at the prompt.

    Returns:
        An :class:`Answer`, :data:`QUIT`, ``"help"``, or a hint about what was wrong.
    """
    words = line.strip().split()
    if not words:
        return f"type an answer ({ANSWERS.typed_list()}; help lists them)"
    name = _TYPED.get(words[0].lower())
    if name == "push":
        return _push(words[1:])
    if name == "move":
        vector = _vector(words[1:], "move")
        return vector if isinstance(vector, str) else Answer(kind="move", position=vector)
    if name is not None and len(words) == 1:
        if name == "quit":
            return QUIT
        return "help" if name == "help" else Answer(kind=name)  # type: ignore[arg-type]
    return f"unknown answer {line.strip()!r}; type help for the list"


def parse_json_answer(line: str) -> Parsed:
    """One line of the JSON-lines protocol: an :class:`Answer`, :data:`QUIT`, or an error message
    (read within limits by :func:`~lira_cli.query.answers.parse_answer_line`)."""
    answer = parse_answer_line(line)
    if answer is None:
        return QUIT
    return answer.message if isinstance(answer, Invalid) else answer


__all__ = ["QUIT", "TEXT_HELP", "Parsed", "Quit", "parse_json_answer", "parse_text_answer"]
