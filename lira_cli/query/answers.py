"""One answer line of the JSON-lines protocol, read within the limits a file has.

A program (or a fuzzer) can send anything on a line: a number of thousands of
digits, brackets nested a hundred thousand deep, megabytes. Each is a
malformed answer like any other (the front end says ``invalid`` and asks
again), never an error of lira: the line is measured before it is parsed,
integers too long for a float are read as floats (then refused as not
finite), and what the JSON parser still raises on absurd input is caught.
"""

from __future__ import annotations

import contextlib
import json
import math
import re
from collections.abc import Iterator
from typing import Any, TextIO

from pydantic import ValidationError

from ..model import Answer
from ..model.answers import ANSWERS
from ..model.task import FARTHEST
from .events import Invalid

#: The longest answer line read (an answer is a few dozen characters).
MAX_LINE = 64 * 1024
#: The deepest nesting of brackets read (an answer has two levels).
MAX_DEPTH = 32
#: Integers with more digits than this are read as floats: a float holds no more anyway.
_INT_DIGITS = 18

_STRINGS = re.compile(r'"(?:[^"\\]|\\.)*"')


def answer_lines(stream: TextIO) -> Iterator[str]:
    """The lines of the teacher's (or a program's) stream, without their newline.

    Bytes that are not UTF-8 become U+FFFD, so that such a line is a malformed
    answer like any other instead of ending the query with a decoding error.
    """
    reconfigure = getattr(stream, "reconfigure", None)
    if reconfigure is not None:
        # A stream that cannot change its decoding is read as it is.
        with contextlib.suppress(ValueError, OSError):
            reconfigure(errors="replace")
    for line in stream:
        yield line.rstrip("\n")


def _depth(line: str) -> int:
    """How deep brackets nest in ``line``, strings aside."""
    bare = _STRINGS.sub("", line)
    depth = deepest = 0
    for char in bare:
        if char in "[{":
            depth += 1
            deepest = max(deepest, depth)
            if deepest > MAX_DEPTH:
                break
        elif char in "]}":
            depth -= 1
    return deepest


def _integer(text: str) -> int | float:
    return float(text) if len(text.lstrip("-")) > _INT_DIGITS else int(text)


def _read(line: str) -> Any:
    """The JSON value of ``line``, or the reason it cannot be one (a :class:`str` in a tuple)."""
    if len(line) > MAX_LINE:
        return (f"a line of {len(line)} characters; an answer is at most {MAX_LINE}",)
    if line.count("[") + line.count("{") > MAX_DEPTH and _depth(line) > MAX_DEPTH:
        return (f"brackets nested more than {MAX_DEPTH} deep; an answer has two levels",)
    try:
        return json.loads(line, parse_int=_integer)
    except json.JSONDecodeError as err:
        return (f"not valid JSON: {err.msg} at column {err.colno}",)
    except RecursionError:
        return ("not valid JSON: nested too deeply",)
    except (ValueError, OverflowError) as err:
        return (f"not valid JSON: {str(err).split(';')[0]}",)


def _finite_triple(value: Any) -> bool:
    return (
        isinstance(value, list)
        and len(value) == 3
        and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            for v in value
        )
    )


def parse_answer_line(line: str) -> Answer | Invalid | None:
    """One line of the JSON-lines protocol; nothing a line holds raises.

    Returns:
        An :class:`Answer`, None for ``{"answer": "quit"}``, or else an
        :class:`Invalid` event saying what is wrong with the line.
    """
    found = _answer(line)
    return Invalid(found) if isinstance(found, str) else found


def _answer(line: str) -> Answer | str | None:  # noqa: PLR0911 - one return per kind of mistake
    data = _read(line)
    if isinstance(data, tuple):
        return f"{data[0]}"
    if not isinstance(data, dict) or "answer" not in data:
        return 'expected an object with an "answer" field, e.g. {"answer": "yes"}'
    kind = data["answer"]
    if kind == "quit":
        return None
    extra = set(data) - {"answer", "direction", "position"}
    if extra:
        names = ", ".join(sorted(extra))
        return f"unknown field{'s' if len(extra) != 1 else ''} {names[:200]}"
    if kind == "push" and not _finite_triple(data.get("direction")):
        return 'a push needs "direction": [dx, dy, dz] with three finite numbers'
    if kind == "push" and not any(data["direction"]):
        return "a push needs a direction of non-zero length"
    if kind == "move" and not _finite_triple(data.get("position")):
        return 'a move needs "position": [x, y, z] with three finite numbers'
    if kind == "move" and max(abs(v) for v in data["position"]) > FARTHEST:
        return f"a move needs a position within {FARTHEST:.0f} m of the base"
    try:
        return Answer(kind=kind, direction=data.get("direction"), position=data.get("position"))
    except ValidationError as err:
        problem = err.errors()[0]
        where = ".".join(str(p) for p in problem["loc"])
        answers = ", ".join(ANSWERS.names(protocol=True))
        return f"{where}: {problem['msg']} (answers: {answers})".replace("kind", "answer")
