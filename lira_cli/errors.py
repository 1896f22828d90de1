"""One error hierarchy for lira.

The core raises these with a sentence that names the file, the value and the
fix; the CLI turns them into one line on stderr (plus ``details`` when a table
is the clearest way to show the problem) and the exit code of the class.

The core names a setting in backticks, by its name (`max_gap`); a front end
shows it in its own terms (the CLI as its flag, ``--max-gap``). See
:data:`SETTING`.
"""

from __future__ import annotations

import importlib
import re
from collections.abc import Callable, Sequence
from typing import Any

#: A setting named in a message: `max_gap`.
SETTING = re.compile(r"`([a-z][a-z0-9_]*)`")

#: How the core says a warning without printing it: the CLI writes it on stderr.
Warn = Callable[[str], None]
#: How the core says how far a reading got: ``(messages read, of how many, if known)``.
ProgressCallback = Callable[[int, int | None], None]


class LiraError(Exception):
    """Root of every error lira reports to the user.

    Args:
        message: One sentence: which file, what is wrong, what to do.
        details: Extra lines (a table, one validation error per line) printed
            under the message.
    """

    exit_code = 1
    #: False for a stop the user asked for, which is said as a note.
    is_failure = True
    #: True when a query it stops keeps what was resolved, as a quit does (a lost robot).
    keeps_progress = False

    def __init__(self, message: str, details: Sequence[str] = ()) -> None:
        super().__init__(message)
        self.message = message
        self.details = list(details)
        #: A front end has already told a program (``--protocol jsonl``'s ``error`` event).
        self.reported = False
        #: Events that came before it and no front end showed yet (a robot's ``connected``
        #: and ``status``): a program is told them first.
        self.events: list[dict[str, object]] = []

    def __str__(self) -> str:
        return self.message

    def __reduce__(self) -> tuple[type[LiraError], tuple[str, list[str]]]:
        # Sent back from a worker process with its details.
        return (type(self), (self.message, self.details))


class UsageError(LiraError):
    """The command line asks for something impossible (exit code 2)."""

    exit_code = 2


class RecordingError(LiraError):
    """A file is not a recording, or nothing usable is left in it."""


class RoleError(LiraError):
    """A role (EE, gripper, frame, base) is missing or ambiguous."""


class DataError(LiraError):
    """The data of a recording cannot be used as a demonstration."""


class ModelError(LiraError):
    """A task file is not a valid lira task model."""


class SceneError(LiraError):
    """A scene cannot be used for a query."""


class QuitRequested(LiraError):  # noqa: N818 - the teacher's request, not a failure
    """The teacher stopped a query session; nothing is written (exit 130, or 143 after SIGTERM).

    Not a failure: the CLI says it as a note, not as an error.
    """

    is_failure = False

    @property
    def exit_code(self) -> int:  # type: ignore[override]
        """130 for a quit or Ctrl-C, 143 when SIGTERM stopped it."""
        return stop_exit_code()


class _Stop:
    """Whether SIGTERM (rather than Ctrl-C) stopped this run of a command."""

    terminated = False


_STOP = _Stop()


def sigterm_handler() -> Callable[[int, object], None]:
    """A SIGTERM handler for one run of a command: it stops lira as Ctrl-C does (the same
    clean-up: temporary files removed, a query keeps what it resolved, the lock released),
    and :func:`stop_exit_code` then says 143 (128 + 15), which a supervisor reads as SIGTERM.
    """
    _STOP.terminated = False

    def handler(signum: int, frame: object) -> None:
        _STOP.terminated = True
        raise KeyboardInterrupt

    return handler


def stop_exit_code(code: int | None = None) -> int:
    """The exit code of a stopped run: 143 after SIGTERM, else 130 (Ctrl-C, quit).

    Args:
        code: The code the stop was given (typer says 130 for any interrupt); another
            code is kept.
    """
    if code is not None and code != 130:
        return code
    return 143 if _STOP.terminated else 130


def plural(count: int, word: str) -> str:
    """``1 answer``, ``2 answers``: a count and its noun, in every message."""
    return f"{count} {word}{'s' if count != 1 else ''}"


def missing(path: object, what: str, fix: str) -> str:
    """Why ``path`` cannot be read as ``what``: absent, or a link that leads nowhere."""
    from pathlib import Path  # noqa: PLC0415 - errors imports nothing else at start-up

    if Path(str(path)).is_symlink():
        return f"{path}: a symbolic link that leads nowhere (a missing target, or a loop of links); {fix}"
    return f"{path}: no such {what}; {fix}"


def optional_module(name: str, need: str, install: str) -> Any:
    """The module ``name`` of an optional extra, or a usage error that says what needs it
    and the command that installs it (``need; install it with: install``)."""
    try:
        return importlib.import_module(name)
    except ImportError:
        msg = f"{need}; install it with: {install}"
        raise UsageError(msg) from None
