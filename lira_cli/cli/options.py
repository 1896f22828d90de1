"""What several commands share: the role flags, the panels, and the checks of flags and outputs.

A help text may name a default or a registry as ``{name}``: :func:`fill_help`
puts the value in when help is shown, read from the settings' own fields and
the registries (:data:`HELP_VALUES`), so that no default is written twice and
``lira --help`` loads none of the core.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Collection, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Literal

import typer

from ..errors import LiraError, UsageError, plural

if TYPE_CHECKING:
    from ..demo.roles import RoleSpec

#: How a query talks to the teacher: a prompt for people, or JSON lines for programs.
Protocol = Literal["text", "jsonl"]

#: ``-``: standard output for -o, --out and --plan, standard input for a task to read.
STDOUT = Path("-")

ROLES = "Roles"
LEARNING = "Learning thresholds"
QUERY = "Query"
VIEW = "View"

EeOption = Annotated[
    str | None,
    typer.Option(
        "--ee",
        help="End-effector pose: a {pose_types} topic, or tf:FRAME.",
        rich_help_panel=ROLES,
        show_default=False,
    ),
]
GripperOption = Annotated[
    str | None,
    typer.Option(
        "--gripper",
        help="Gripper topic: sensor_msgs/JointState (finger joints summed), std_msgs Float32/Float64 (width) or Bool (true = closed).",
        rich_help_panel=ROLES,
        show_default=False,
    ),
]
FrameOption = Annotated[
    list[str] | None,
    typer.Option(
        "--frame",
        help="A candidate frame: TOPIC, NAME=TOPIC or tf:FRAME (repeatable). Default: every object pose topic and non-robot TF frame.",
        rich_help_panel=ROLES,
        show_default=False,
    ),
]
BaseOption = Annotated[
    str | None,
    typer.Option(
        "--base",
        help="Frame the robot is commanded in; every pose is expressed in it. Default: the end-effector source's frame.",
        rich_help_panel=ROLES,
        show_default=False,
    ),
]
WorkersOption = Annotated[
    int | None,
    typer.Option(
        "--workers",
        help="Read this many recordings at once, in worker processes (the result is the same). Default: one per file, at most one per core, and none for recordings of under {worker_mib} MiB in all.",
        min=1,
        show_default=False,
    ),
]
JsonOption = Annotated[bool, typer.Option("--json", help="Print JSON for programs.")]
TaskArgument = Annotated[Path, typer.Argument(help="Task file.")]
NoRulesOption = Annotated[
    bool,
    typer.Option(
        "--no-rules",
        help="Ask segment by segment only: no rule question for segments that share a relation (a JSON-lines client that knows no rule event needs it).",
        rich_help_panel=QUERY,
    ),
]
TASK_FILE = Path("task.json")


def grouping_option(help_text: str, panel: str | None) -> Any:
    """``--grouping-distance``, whose default is the query settings' own."""
    return typer.Option(
        "--grouping-distance",
        help=f"{help_text} \\[default: {{grouping_distance}}]",
        rich_help_panel=panel,
        show_default=False,
    )


def role_spec(
    ee: str | None = None,
    gripper: str | None = None,
    frame: list[str] | None = None,
    base: str | None = None,
) -> RoleSpec:
    """The roles the flags name (None: found in the recording); an empty one is refused."""
    from ..demo.roles import RoleSpec

    for flag, value in (("--ee", ee), ("--gripper", gripper), ("--base", base)):
        if value is not None and not value.strip():
            msg = f"{flag} is empty; name a topic or a frame, or leave the flag out"
            raise UsageError(msg)
    if any(not f.strip() for f in frame or []):
        msg = "--frame is empty; name a topic, NAME=TOPIC or tf:FRAME, or leave the flag out"
        raise UsageError(msg)

    return RoleSpec(ee=ee, gripper=gripper, frames=list(frame or []), base=base)


def given(**flags: Any) -> dict[str, Any]:
    """The flags that were given (not None), by setting name."""
    return {name: value for name, value in flags.items() if value is not None}


def listing(names: Sequence[str], most: int = 10) -> str:
    """``a, b, c``, or the first ``most`` names and how many more."""
    if len(names) <= most:
        return ", ".join(names)
    return f"{', '.join(names[:most])} ... and {len(names) - most} more"


def check_numbers(
    positive: dict[str, float | None] | None = None,
    non_negative: dict[str, float | None] | None = None,
) -> None:
    """Flags must be finite numbers (and > 0 or >= 0); checked before anything is read."""
    for flag, value in {**(positive or {}), **(non_negative or {})}.items():
        if value is not None and not math.isfinite(value):
            msg = f"{flag} must be a finite number, got {value}"
            raise UsageError(msg)
    for flag, value in (positive or {}).items():
        if value is not None and value <= 0:
            msg = f"{flag} must be greater than 0, got {value:g}"
            raise UsageError(msg)
    for flag, value in (non_negative or {}).items():
        if value is not None and value < 0:
            msg = f"{flag} must not be negative, got {value:g}"
            raise UsageError(msg)


def check_output(path: Path, flag: str, inputs: Sequence[Path]) -> None:
    """An output must be a file in an existing folder, and none of the inputs (``-``: stdout)."""
    if path == STDOUT:
        return
    if path.is_dir():
        msg = f"{flag} {path} is a directory; give a file name"
        raise UsageError(msg)
    folder = path.parent if str(path.parent) else Path()
    if not folder.is_dir():
        msg = f"{flag} {path}: the folder {folder} does not exist"
        raise UsageError(msg)
    resolved = path.resolve()
    for source_given in inputs:
        source = source_given.resolve()
        if resolved == source or (source.is_dir() and source in resolved.parents):
            msg = f"{flag} {path} would overwrite the input {source_given}; write the output elsewhere"
            raise UsageError(msg)


def refuse_to_replace(target: Path, flag: str = "-o") -> None:
    """Keep the teacher's answers, and files that are not task files, unless --force."""
    from ..model import load_model

    try:
        existing = load_model(target)
    except LiraError:
        msg = f"{target} exists and is not a lira task file; write elsewhere with {flag}, or pass --force to replace it"
        raise UsageError(msg) from None
    if existing.history:
        instead = (
            f"add demonstrations with --into {target}, write elsewhere with -o"
            if flag == "-o"
            else f"query that task itself, write elsewhere with {flag}"
        )
        doing = "learning anew" if flag == "-o" else "this query"
        msg = (
            f"{target} holds {plural(len(existing.history), 'answer')} of the teacher that {doing} would "
            f"discard; {instead}, or pass --force"
        )
        raise UsageError(msg)


def refuse_a_foreign_plan(plan: Path) -> None:
    """A --plan file that exists must be a plan lira wrote, unless --force."""
    from ..model import Plan

    try:
        Plan.model_validate_json(plan.read_bytes())
    except (OSError, ValueError):
        msg = f"--plan {plan} exists and is not a lira plan; write the plan elsewhere, or pass --force to replace it"
        raise UsageError(msg) from None


def _defaults(settings: type) -> dict[str, str]:
    return {
        f.name: f"{f.default:g}" if isinstance(f.default, float) else str(f.default)
        for f in dataclasses.fields(settings)
        if f.default is not dataclasses.MISSING and f.default is not None
    }


def _help_values(wanted: Collection[str]) -> dict[str, str]:
    """The values of the ``{name}`` placeholders in ``wanted`` (and the cheap others)."""
    from typing import get_args

    from ..demo.settings import CHANGE_FRACTION, Settings
    from ..live.settings import FeelSettings, RobotSettings
    from ..model.answers import ANSWERS
    from ..model.kinds import Feedback
    from ..parallel import WORKER_BYTES
    from ..query.settings import MOVE_FACTOR, QuerySettings

    values = {
        **_defaults(Settings),
        **_defaults(QuerySettings),
        "worker_mib": str(WORKER_BYTES // 2**20),
        "move_factor": f"{MOVE_FACTOR:g}",
        "width_change_percent": f"{100 * CHANGE_FRACTION:g}",
        **_defaults(RobotSettings),
        **_defaults(FeelSettings),
        "feedback_modes": ", ".join(
            f"{mode} ({ANSWERS.offered_text(mode)})" for mode in get_args(Feedback)
        ),
    }
    if "pose_types" in wanted:  # the readers' registry loads numpy and the containers
        from ..extract.poses import POSE_READERS

        short = [t.split("/")[-1] for t in POSE_READERS]
        values["pose_types"] = ", ".join(short[:-1]) + " or " + short[-1]
    return values


#: Values the help texts name as ``{name}``, computed when help is shown.
HELP_VALUES: Callable[[Collection[str]], dict[str, str]] = _help_values


def fill_help(text: str, values: dict[str, str]) -> str:
    """``text`` with each ``{name}`` of ``values`` put in (other braces left alone)."""
    for name, value in values.items():
        text = text.replace("{" + name + "}", value)
    return text
