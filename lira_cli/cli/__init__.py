"""The ``lira`` command: a thin layer that parses flags, calls the core and renders."""

from __future__ import annotations

from .app import app


def main() -> None:
    """Entry point of the ``lira`` console script."""
    app()


__all__ = ["app", "main"]
