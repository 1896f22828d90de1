"""Where the CLI writes: tables on stdout, diagnostics and progress on stderr."""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, TextIO, cast

from ..errors import SETTING, LiraError

# rich is imported where a console is made: every command starts without it (about 35 ms),
# and lira learn forks its readers before any console is needed.
if TYPE_CHECKING:
    from rich.console import Console
    from rich.progress import Progress

    from ..errors import ProgressCallback

PROGRAM = "lira"

#: Setting name to the flag that sets it (``max_gap`` to ``--max-gap``), from the commands.
_FLAGS: dict[str, str] = {}


def use_flags(flags: dict[str, str]) -> None:
    """Name settings in messages by these flags from now on."""
    _FLAGS.update(flags)


def in_flags(text: str) -> str:
    """A core message with each setting it names (`max_gap`) shown as its flag (--max-gap)."""
    return SETTING.sub(lambda m: _FLAGS.get(m.group(1), m.group(1)), text)


#: Width of tables written to a pipe or file, where nothing wraps them.
PIPE_WIDTH = 200


class _Plain:
    """A stream that says it takes ASCII: rich then draws tables and trees with ``-``, ``|``
    and ``+`` instead of box-drawing characters (the text itself is written as it is). Lines
    lose the spaces rich pads them with at their end, so that a program reading them sees
    each line as written."""

    encoding = "ascii"

    def __init__(self, stream: TextIO) -> None:
        self._stream = stream

    def write(self, text: str) -> int:
        *whole, rest = text.split("\n")
        return self._stream.write("".join(f"{line.rstrip(' ')}\n" for line in whole) + rest)

    def flush(self) -> None:
        self._stream.flush()

    def isatty(self) -> bool:
        return False


def stdout_console() -> Console:
    """A console on the current stdout (tests swap it); when it is not a terminal, plain,
    wide for tables, and with every line of text whole (never wrapped)."""
    from rich.console import Console

    if sys.stdout.isatty():
        return Console(file=sys.stdout, highlight=False)
    plain = cast("TextIO", _Plain(sys.stdout))
    return Console(file=plain, highlight=False, width=PIPE_WIDTH, soft_wrap=True)


def stderr_console() -> Console:
    """A console on the current stderr."""
    from rich.console import Console

    return Console(file=sys.stderr, highlight=False)


def one_line(message: str) -> str:
    """``message`` on one line: a newline or other control character (in a file name) escaped."""
    return "".join(c if c.isprintable() or c == "\t" else repr(c)[1:-1] for c in message)


def error_line(message: str, details: Sequence[str] = ()) -> None:
    """``lira: error: message`` on stderr, then any detail lines (a table, field errors)."""
    stream = sys.stderr
    stream.write(f"{PROGRAM}: error: {one_line(in_flags(message))}\n")
    for line in details:
        stream.write(f"  {one_line(in_flags(line))}\n")
    stream.flush()


def said_before_start(err: LiraError) -> None:
    """An error that stopped a query before its session started, as the JSON-lines
    protocol's ``error`` and ``done`` events on stdout."""
    for event in (
        *err.events,
        {"event": "error", "message": err.message},
        {"event": "done", "questions": 0, "written": None},
    ):
        sys.stdout.write(json.dumps(event) + "\n")
    sys.stdout.flush()


def warning_line(message: str) -> None:
    """``lira: warning: message`` on stderr."""
    sys.stderr.write(f"{PROGRAM}: warning: {one_line(in_flags(message))}\n")
    sys.stderr.flush()


def note_line(message: str) -> None:
    """``lira: message`` on stderr (informational)."""
    sys.stderr.write(f"{PROGRAM}: {one_line(in_flags(message))}\n")
    sys.stderr.flush()


class ReadProgress:
    """A progress bar per recording on stderr, shown only on a terminal."""

    def __init__(self, progress: Progress | None) -> None:
        self._progress = progress

    def __call__(self, path: Path) -> ProgressCallback | None:
        progress = self._progress
        if progress is None:
            return None
        task = progress.add_task(f"reading {path.name}", total=None)

        def update(done: int, total: int | None) -> None:
            progress.update(task, completed=done, total=total)

        return update


def _may_be_terminal(stream: TextIO) -> bool:
    """Whether rich could take ``stream`` for a terminal: it is one, or the environment says
    to treat it as one. When not, no console (and no import of rich) is needed to know."""
    if os.environ.get("TTY_COMPATIBLE", "") or "FORCE_COLOR" in os.environ:
        return True
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):  # no isatty, or a closed stream
        return False


@contextmanager
def read_progress() -> Iterator[ReadProgress]:
    """Progress bars (messages read of the topics lira uses) while recordings are read,
    drawn only on a terminal (worker processes send theirs here)."""
    console = stderr_console() if _may_be_terminal(sys.stderr) else None
    if console is None or not console.is_terminal:
        yield ReadProgress(None)
        return
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
    )

    progress = Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("messages"),
        TimeElapsedColumn(),
        console=console,
        transient=True,
    )
    with progress:
        yield ReadProgress(progress)
