"""Typer's group with lira's error handling around every command."""

from __future__ import annotations

import difflib
import os
import re
import signal
import sys
import threading
import traceback
import warnings
from collections.abc import Sequence
from typing import Any

import typer
from typer.core import TyperGroup

from ..errors import LiraError, sigterm_handler, stop_exit_code
from .options import HELP_VALUES, fill_help
from .output import error_line, note_line, use_flags

_TRACEBACK_FLAG = "--traceback"


def _wants_traceback(args: Sequence[str]) -> bool:
    before_separator = list(args[: list(args).index("--")] if "--" in args else args)
    return _TRACEBACK_FLAG in before_separator or os.environ.get("LIRA_TRACEBACK", "") not in (
        "",
        "0",
    )


def flag_names(group: TyperGroup) -> dict[str, str]:
    """Every option's setting name to its long flag, over the group's commands."""
    ctx = typer.Context(group, info_name="lira")
    flags: dict[str, str] = {}
    for name in group.list_commands(ctx):
        command = group.get_command(ctx, name)
        for param in command.params if command is not None else []:
            long = [o for o in param.opts if o.startswith("--")]
            if param.name and long:
                flags.setdefault(param.name, max(long, key=len))
    return flags


#: Words shown for the values of options and arguments, instead of their Python types.
METAVARS = {
    "demos": "DEMO",
    "recordings": "RECORDING",
    "task": "TASK",
    "scene": "SCENE",
    "into": "TASK",
    "output": "FILE",
    "out": "FILE",
    "plan": "FILE",
    "ee": "SOURCE",
    "gripper": "TOPIC",
    "frame": "NAME=SOURCE",
    "base": "FRAME",
    "intended": "SEG=FRAME",
    "at": "SECONDS",
    "max_gap": "SECONDS",
    "min_dwell": "SECONDS",
    "wait": "SECONDS",
    "motion_timeout": "SECONDS",
    "event_timeout": "SECONDS",
    "view_linger": "SECONDS",
    "push_time": "SECONDS",
    "move_rest": "SECONDS",
    "answer_wait": "SECONDS",
    "push_force": "NEWTONS",
    "grouping_angle": "RAD",
    "variance_tolerance": "M2",
    "workers": "N",
    "scenes": "N",
    "seed": "N",
    "undo": "N",
    "view_port": "PORT",
}
_BY_TYPE = {"float": "M", "int": "N", "str": "TEXT", "Path": "FILE"}


def word_metavars(group: TyperGroup) -> None:
    """Name every value in help as a word (``DEMO...``, ``M``, ``FILE``); flags take none."""
    ctx = typer.Context(group, info_name="lira", **group.context_settings)
    for param in [*group.params, group.get_help_option(ctx)]:
        if param is not None and getattr(param, "is_flag", False) and param.metavar is None:
            param.metavar = ""
    for name in group.list_commands(ctx):
        command = group.get_command(ctx, name)
        if command is None:
            continue
        help_option = command.get_help_option(typer.Context(command, info_name=name, parent=ctx))
        params: list[Any] = [*command.params, help_option]
        for param in params:
            if param is None or param.metavar is not None or param.name is None:
                continue
            if param.param_type_name == "argument":
                # The word says it; the type column would repeat it as a Python type.
                param.display_type_rich = lambda ctx: None
            if getattr(param, "is_flag", False):
                param.metavar = ""
            elif param.name in METAVARS:
                param.metavar = METAVARS[param.name]
            else:
                bare = getattr(param, "bare_type", lambda: "")()
                param.metavar = _BY_TYPE.get(bare)


def _wants_help(argv: Sequence[str]) -> bool:
    return (
        not argv
        or any(a in ("-h", "--help") for a in argv)
        or any(k.startswith("_LIRA_COMPLETE") for k in os.environ)
    )


def fold_long_words() -> None:
    """Help texts break a word longer than their column (a topic name) instead of cutting
    it with an ellipsis: typer makes each text with ``rich_utils._make_rich_text`` and
    rich's table columns cut by default. Left alone if typer moves that function."""
    from typer import rich_utils  # noqa: PLC0415 - rich is imported only when help is drawn

    make = getattr(rich_utils, "_make_rich_text", None)
    if make is None or getattr(make, "folds", False):
        return

    def folding(*args: Any, **kwargs: Any) -> Any:
        text = make(*args, **kwargs)
        if getattr(text, "overflow", "") is None:
            text.overflow = "fold"
        return text

    folding.folds = True  # type: ignore[attr-defined]
    rich_utils._make_rich_text = folding


def help_defaults(group: TyperGroup, argv: Sequence[str]) -> None:
    """Put the settings' defaults and the registries' names (``{name}``) into the help texts
    of the commands named in ``argv`` (``lira --help`` shows no option's help: none)."""
    ctx = typer.Context(group, info_name="lira")
    named = [group.get_command(ctx, a) for a in argv if a in group.list_commands(ctx)]
    params = [(p, getattr(p, "help", None) or "") for c in named if c for p in c.params]
    wanted = {m for _, text in params for m in re.findall(r"\{(\w+)\}", text)}
    if not wanted:
        return
    values = HELP_VALUES(wanted)
    for param, text in params:
        if "{" in text:
            param.help = fill_help(text, values)  # type: ignore[attr-defined]


class LiraGroup(TyperGroup):
    """Typer's group with lira's error handling around every command.

    Errors of the core (:class:`~lira_cli.errors.LiraError`) become one line
    on stderr and the exit code of their class; ``--traceback`` (anywhere on
    the command line, or ``LIRA_TRACEBACK=1``) shows the stack as well.
    """

    def main(  # type: ignore[override]
        self,
        args: Sequence[str] | None = None,
        prog_name: str | None = None,
        complete_var: str | None = None,
        standalone_mode: bool = True,
        **extra: Any,
    ) -> Any:
        """Run a command; turn every failure into one line on stderr and an exit code."""
        argv = list(sys.argv[1:] if args is None else args)
        show_traceback = _wants_traceback(argv)
        if "--" in argv:
            cut = argv.index("--")
            argv = [a for a in argv[:cut] if a != _TRACEBACK_FLAG] + argv[cut:]
        else:
            argv = [a for a in argv if a != _TRACEBACK_FLAG]
        use_flags(flag_names(self))
        word_metavars(self)
        if _wants_help(argv):
            help_defaults(self, argv)
            fold_long_words()
        if not argv:
            # No command: the overview, as `lira --help` prints it.
            typer.echo(self.get_help(typer.Context(self, info_name=prog_name or "lira")))
            code = 0
        else:
            # SIGTERM stops lira as Ctrl-C does: temporary files are removed, a query keeps
            # what it resolved, and the lock on the task is released.
            previous = _on_sigterm(sigterm_handler())
            try:
                # Overflow in absurd input is caught where it matters; never a raw numpy warning.
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", RuntimeWarning)
                    code = _run(
                        self, argv, prog_name or "lira", complete_var, show_traceback, extra
                    )
            finally:
                _on_sigterm(previous)
        if standalone_mode:
            sys.exit(code)
        return code


#: How alike a flag must be to the one typed to be suggested (difflib's ratio; --bogus is
#: 0.62 like --base, --forse is 0.86 like --force).
SUGGEST_RATIO = 0.75


def close_matches(typed: str, flags: Sequence[str]) -> list[str]:
    """The flags close enough to ``typed`` to be what was meant, most alike first."""
    scored = [(difflib.SequenceMatcher(None, typed, f).ratio(), f) for f in flags]
    return [f for ratio, f in sorted(scored, reverse=True) if ratio >= SUGGEST_RATIO]


def _on_sigterm(handler: Any) -> Any:
    """Set the SIGTERM handler (in the main thread only); the previous one."""
    if threading.current_thread() is not threading.main_thread() or handler is None:
        return None
    return signal.signal(signal.SIGTERM, handler)


def _run(
    group: LiraGroup,
    argv: list[str],
    prog_name: str,
    complete_var: str | None,
    show_traceback: bool,
    extra: dict[str, Any],
) -> int:
    try:
        result = TyperGroup.main(
            group,
            args=argv,
            prog_name=prog_name,
            complete_var=complete_var,
            standalone_mode=False,
            **extra,
        )
    except (typer.Exit, typer.Abort, KeyboardInterrupt, EOFError) as err:
        exit_code = getattr(err, "exit_code", None)
        return stop_exit_code(None if exit_code is None else int(exit_code))
    except Exception as err:  # noqa: BLE001 - every failure becomes one line, not a traceback
        if show_traceback:
            traceback.print_exc()
        return _report(err)
    return stop_exit_code(int(result)) if isinstance(result, int) else 0  # typer says 130


def _report(err: Exception) -> int:
    """Say a failure in one line (and the detail lines of a LiraError); its exit code."""
    if isinstance(err, LiraError):
        if err.is_failure:
            error_line(err.message, err.details)
        else:
            note_line(err.message)
        return err.exit_code
    if isinstance(err, typer.TyperException):
        # The parser's usage errors (unknown option, bad value).
        possible = getattr(err, "possibilities", None)  # click's NoSuchOption (typer's own copy)
        if possible:
            err.possibilities = close_matches(str(getattr(err, "option_name", "")), possible)  # type: ignore[attr-defined]
        ctx = getattr(err, "ctx", None)
        where = f" (see '{ctx.command_path} --help')" if ctx is not None else ""
        error_line(f"{err.format_message()}{where}")
        return int(err.exit_code)
    if isinstance(err, OSError):
        # The system refused a path (too long, a loop of links, no permission).
        where = f"{err.filename}: " if err.filename else ""
        error_line(f"{where}{err.strerror or err}; check the path")
        return 2
    if isinstance(err, MemoryError):
        error_line(
            "ran out of memory: a recording or task asks for more than there is (damaged sizes?)"
        )
        return 1
    error_line(f"internal error: {type(err).__name__}: {err}; rerun with --traceback and report it")
    return 1
