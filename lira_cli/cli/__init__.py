"""The ``lira`` command: a thin layer that parses flags, calls the core and renders."""

from __future__ import annotations

import atexit
import os
import sys
import threading

from .app import app


def main() -> None:
    """Entry point of the ``lira`` console script."""
    try:
        app()
    except SystemExit as done:
        _exit(done.code)
    _exit(0)


def _exit(code: object) -> None:
    """End the process with ``code``, skipping the interpreter's teardown where it is safe.

    Tearing down numpy, scipy, pydantic and typer takes about 80 ms, longer than
    reading a small recording. Every output has been written (and renamed into
    place) by now; the exit functions still run and the standard streams are
    flushed first. With another thread running, or an exit that is not a plain
    code, Python's own exit is used.
    """
    if code is None:
        code = 0
    if not isinstance(code, int) or threading.active_count() > 1:
        raise SystemExit(code)
    try:
        sys.stdout.flush()
        sys.stderr.flush()
    except (OSError, ValueError):
        raise SystemExit(code) from None  # a closed pipe: Python's exit reports it as usual
    atexit._run_exitfuncs()  # what interpreter shutdown would run first
    os._exit(code)


__all__ = ["app", "main"]
