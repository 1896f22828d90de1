"""The ``lira`` command: the typer app, assembled from one module per command."""

from __future__ import annotations

from typing import Annotated

import typer

from .. import __version__
from . import coercion, history, inspect, learn, query, simulate, topics, view
from .group import LiraGroup

coercion.install()

app = typer.Typer(
    cls=LiraGroup,
    name="lira",
    help=(
        "Learn pick-and-place goals from a few demonstrations and ask the teacher where "
        "they are ambiguous (LIRA, CoRL 2020). Add --traceback to any command to see the stack of an error."
    ),
    no_args_is_help=True,
    context_settings={"help_option_names": ["-h", "--help"]},
    pretty_exceptions_enable=False,
)


def _print_version(value: bool) -> None:
    if value:
        typer.echo(f"lira {__version__}")
        raise typer.Exit(0)


@app.callback()
def _root(
    version: Annotated[
        bool,
        typer.Option(
            "--version",
            "-V",
            help="Print the version and exit.",
            is_eager=True,
            callback=_print_version,
        ),
    ] = False,
    show_traceback: Annotated[
        bool,
        typer.Option(
            "--traceback", help="Show the stack trace of an error (works anywhere on the line)."
        ),
    ] = False,
) -> None:
    """Learn pick-and-place goals and resolve their ambiguity interactively."""


# The order of the commands in `lira --help`.
for command in (
    learn.learn,
    topics.topics,
    inspect.inspect,
    query.query,
    view.view,
    view.plot,
    simulate.simulate,
    history.history,
):
    app.command()(command)

__all__ = ["app"]
