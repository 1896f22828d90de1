"""``lira learn``, ``lira topics``, ``lira inspect``."""

from __future__ import annotations

import json
import math
import shlex
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Literal

import typer

from .. import __version__
from ..errors import LiraError, UsageError
from ..model.kinds import Feedback
from ..parallel import default_workers
from .group import LiraGroup
from .output import in_flags, note_line, read_progress, stdout_console, warning_line

# Each command imports the core it needs when it runs, so that `lira --help`
# and every parser error answer before numpy, scipy, pydantic or the
# recording libraries load.
if TYPE_CHECKING:
    from ..demo.roles import RoleSpec
    from ..query import QuerySettings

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

Protocol = Literal["text", "jsonl"]

ROLES = "Roles"
LEARNING = "Learning thresholds"

EeOption = Annotated[
    str | None,
    typer.Option(
        "--ee",
        help="End-effector pose: a PoseStamped/TransformStamped/Odometry/FrankaState topic, or tf:FRAME.",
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
        help="Read this many recordings at once, in worker processes (the result is the same). Default: one per file, at most one per core.",
        min=1,
        show_default=False,
    ),
]


def _spec(
    ee: str | None, gripper: str | None, frame: list[str] | None, base: str | None
) -> RoleSpec:
    from ..demo.roles import RoleSpec

    return RoleSpec(ee=ee, gripper=gripper, frames=list(frame or []), base=base)


def _print_version(value: bool) -> None:
    if value:
        typer.echo(f"lira {__version__}")
        raise typer.Exit(0)


@app.callback()
def _root(
    version: Annotated[
        bool,
        typer.Option(
            "--version", help="Print the version and exit.", is_eager=True, callback=_print_version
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


@app.command()
def learn(
    demos: Annotated[
        list[Path],
        typer.Argument(
            help="Demonstrations: MCAP files, ROS1 .bag files, rosbag2 directories or .db3 files.",
            show_default=False,
        ),
    ],
    output: Annotated[
        Path | None,
        typer.Option(
            "--output",
            "-o",
            help="Task file to write. Default: task.json, or the --into file.",
            show_default=False,
        ),
    ] = None,
    into: Annotated[
        Path | None,
        typer.Option(
            "--into",
            help="Add the demonstrations to this task file (feedback is kept).",
            show_default=False,
        ),
    ] = None,
    ee: EeOption = None,
    gripper: GripperOption = None,
    frame: FrameOption = None,
    base: BaseOption = None,
    closed_below: Annotated[
        float | None,
        typer.Option(
            help="Absolute width (m) below which the gripper is closed; give with --open-above. Default: automatic (a fall of 15% of the observed width range below the widest since the last event).",
            rich_help_panel=LEARNING,
            show_default=False,
        ),
    ] = None,
    open_above: Annotated[
        float | None,
        typer.Option(
            help="Absolute width (m) above which the gripper is open; give with --closed-below.",
            rich_help_panel=LEARNING,
            show_default=False,
        ),
    ] = None,
    min_dwell: Annotated[
        float | None,
        typer.Option(
            help="Seconds a gripper state must last to count as an event. [default: 0.1, or the --into task's]",
            rich_help_panel=LEARNING,
            show_default=False,
        ),
    ] = None,
    min_displacement: Annotated[
        float | None,
        typer.Option(
            help="A trailing segment whose end-effector moves less (m) is dropped. [default: 0.01, or the --into task's]",
            rich_help_panel=LEARNING,
            show_default=False,
        ),
    ] = None,
    manipulation_distance: Annotated[
        float | None,
        typer.Option(
            help="A frame within this distance (m) of its start pose relative to the closed gripper is being carried. [default: 0.02, or the --into task's]",
            rich_help_panel=LEARNING,
            show_default=False,
        ),
    ] = None,
    variance_tolerance: Annotated[
        float | None,
        typer.Option(
            help="Keep candidates within this much (m²) of the segment's lowest variance. [default: 0.001, or the --into task's]",
            rich_help_panel=LEARNING,
            show_default=False,
        ),
    ] = None,
    max_gap: Annotated[
        float | None,
        typer.Option(
            help="Longest stretch without samples (s) that interpolation may bridge. [default: 0.5, or the --into task's]",
            rich_help_panel=LEARNING,
            show_default=False,
        ),
    ] = None,
    pairs: Annotated[
        bool,
        typer.Option(
            "--pairs",
            help="Also consider goals relative to every pair of frames (Appendix A).",
            rich_help_panel=LEARNING,
        ),
    ] = False,
    force: Annotated[
        bool,
        typer.Option(
            "--force",
            help="Replace an output file that holds the teacher's feedback; learn demonstrations that agree on no frame.",
        ),
    ] = False,
    workers: WorkersOption = None,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print a JSON summary of what was learned on stdout.")
    ] = False,
) -> None:
    """Learn a task model from demonstrations and write it as JSON."""
    from ..fingerprint import Fingerprints

    # Hashing every file takes as long as the imports below: do both at once.
    fingerprints = Fingerprints([d for d in demos if d.exists()])
    from ..demo.settings import Settings
    from ..learn.pipeline import learn as learn_task
    from ..model import load_model, save_model

    check_numbers(
        positive={"--manipulation-distance": manipulation_distance, "--max-gap": max_gap},
        non_negative={
            "--min-dwell": min_dwell,
            "--min-displacement": min_displacement,
            "--variance-tolerance": variance_tolerance,
            "--closed-below": closed_below,
            "--open-above": open_above,
        },
    )
    from ..recording.registry import check_recording_path

    for demo in demos:
        check_recording_path(demo)
    target = output or into or Path("task.json")
    check_output(target, "-o" if output else "--into" if into else "the task file", demos)
    model_in = load_model(into) if into is not None else None
    if model_in is None and not force and target != STDOUT and target.is_file():
        _refuse_to_replace(target)
    given = {
        name: value
        for name, value in (
            ("closed_below", closed_below),
            ("open_above", open_above),
            ("min_dwell", min_dwell),
            ("min_displacement", min_displacement),
            ("manipulation_distance", manipulation_distance),
            ("variance_tolerance", variance_tolerance),
            ("max_gap", max_gap),
        )
        if value is not None
    }
    settings = Settings(**given, pairs=pairs)
    count = workers if workers is not None else default_workers(len(demos))
    with read_progress(show=count == 1 or len(demos) == 1) as progress:
        model = learn_task(
            demos,
            _spec(ee, gripper, frame, base),
            settings,
            into=model_in,
            given=frozenset(given),
            force=force,
            workers=count,
            warn=warning_line,
            progress=progress,
            fingerprints=fingerprints,
        )
    save_model(model, target)
    resolved = sum(1 for s in model.segments if len(s.valid()) == 1)
    if as_json:
        summary = {
            "written": str(target),
            "demonstrations": [d.source for d in model.demonstrations],
            "base_frame": model.base_frame,
            "frames": model.frames,
            "segments": [
                {
                    "index": s.index,
                    "action": s.action_at_end,
                    "candidates": len(s.candidates),
                    "valid": len(s.valid()),
                }
                for s in model.segments
            ],
            "resolved": resolved,
        }
        typer.echo(json.dumps(summary, indent=2))
        return
    note_line(
        f"wrote {'the task to standard output' if target == STDOUT else target}: "
        f"{len(model.segments)} segments from {len(model.demonstrations)} "
        f"demonstration{'s' if len(model.demonstrations) != 1 else ''}, {resolved} resolved, "
        f"frames {listing(model.frames)}; see 'lira inspect {shlex.quote(str(target))}'"
    )


def listing(names: Sequence[str], most: int = 10) -> str:
    """``a, b, c``, or the first ``most`` names and how many more."""
    if len(names) <= most:
        return ", ".join(names)
    return f"{', '.join(names[:most])} ... and {len(names) - most} more"


def _refuse_to_replace(target: Path, flag: str = "-o") -> None:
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
            f"{target} holds {len(existing.history)} answers of the teacher that {doing} would "
            f"discard; {instead}, or pass --force"
        )
        raise UsageError(msg)


def _refuse_a_foreign_plan(plan: Path) -> None:
    """A --plan file that exists must be a plan lira wrote, unless --force."""
    from ..model import Plan

    try:
        Plan.model_validate_json(plan.read_bytes())
    except (OSError, ValueError):
        msg = f"--plan {plan} exists and is not a lira plan; write the plan elsewhere, or pass --force to replace it"
        raise UsageError(msg) from None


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
    for given in inputs:
        source = given.resolve()
        if resolved == source or (source.is_dir() and source in resolved.parents):
            msg = f"{flag} {path} would overwrite the input {given}; write the output elsewhere"
            raise UsageError(msg)


@app.command()
def topics(
    recordings: Annotated[
        list[Path], typer.Argument(help="Recordings to describe.", show_default=False)
    ],
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON for programs.")] = False,
    ee: EeOption = None,
    gripper: GripperOption = None,
    frame: FrameOption = None,
    base: BaseOption = None,
    workers: WorkersOption = None,
) -> None:
    """Show the topics and TF frames of recordings and the role lira gives each."""
    from ..survey import survey, survey_each
    from .render import render_survey

    spec = _spec(ee, gripper, frame, base)
    count = workers if workers is not None else default_workers(len(recordings))
    if count > 1 and len(recordings) > 1:
        surveys = survey_each(recordings, spec, count)
    else:
        with read_progress() as progress:
            surveys = [survey(path, spec, progress(path)) for path in recordings]
    for warning in (w for s in surveys for w in s.warnings):
        warning_line(warning)
    if as_json:
        listing = [s.as_json() for s in surveys]
        for entry in listing:
            entry["problems"] = [in_flags(p) for p in entry["problems"]]
            entry["warnings"] = [in_flags(w) for w in entry["warnings"]]
        typer.echo(json.dumps({"recordings": listing}, indent=2))
        return
    console = stdout_console()
    for s in surveys:
        render_survey(console, s)


@app.command()
def inspect(
    task: Annotated[Path, typer.Argument(help="Task file.")] = Path("task.json"),
    as_json: Annotated[
        bool, typer.Option("--json", help="Print a JSON summary for programs.")
    ] = False,
) -> None:
    """Show what a task model has learned: per segment, valid and eliminated candidates."""
    from ..model import load_model
    from .render import model_summary, render_model

    model = load_model(task)
    if as_json:
        typer.echo(json.dumps(model_summary(model, task), indent=2))
        return
    render_model(stdout_console(), model, task)


#: ``-``: standard output for -o, --out and --plan, standard input for a task to read.
STDOUT = Path("-")
QUERY = "Query"
VIEW = "View"


@app.command()
def query(
    task: Annotated[Path, typer.Argument(help="Task file.")] = Path("task.json"),
    scene: Annotated[
        Path,
        typer.Option(
            "--scene",
            help="The new scene: a JSON scene file (schemas/scene.schema.json) or a recording.",
            show_default=False,
        ),
    ] = ...,  # type: ignore[assignment]  # required: typer's spelling of no default
    feedback: Annotated[
        Feedback,
        typer.Option(
            help="How the teacher answers: label (yes/no), push (a direction), move (a position).",
            rich_help_panel=QUERY,
        ),
    ] = "label",
    protocol: Annotated[
        Protocol,
        typer.Option(
            help="text: a prompt for people; jsonl: one JSON object per line for programs.",
            rich_help_panel=QUERY,
        ),
    ] = "text",
    grouping_distance: Annotated[
        float,
        typer.Option(
            help="A group holds the goals within half this distance (m) of the goal executed for it.",
            rich_help_panel=QUERY,
        ),
    ] = 0.04,
    grouping_angle: Annotated[
        float | None,
        typer.Option(
            help="Also require orientations within this angle (rad) to group goals.",
            rich_help_panel=QUERY,
            show_default=False,
        ),
    ] = None,
    move_tolerance: Annotated[
        float | None,
        typer.Option(
            help="A move must end this close (m) to a group's goal. Default: twice the grouping distance.",
            rich_help_panel=QUERY,
            show_default=False,
        ),
    ] = None,
    at: Annotated[
        float | None,
        typer.Option(
            "--at",
            help="Scene recording: the frames' poses this many seconds in. Default: each frame's last pose.",
            show_default=False,
        ),
    ] = None,
    ee: EeOption = None,
    frame: FrameOption = None,
    base: BaseOption = None,
    no_map: Annotated[
        bool, typer.Option("--no-map", help="Do not draw the top-down map in the text prompt.")
    ] = False,
    out: Annotated[
        Path | None,
        typer.Option(
            "--out", help="Write the updated task here instead of over TASK.", show_default=False
        ),
    ] = None,
    dry_run: Annotated[
        bool, typer.Option("--dry-run", help="Ask, but write no task file.")
    ] = False,
    plan: Annotated[
        Path | None,
        typer.Option(
            "--plan",
            help="Write the resolved plan (goal, action, frames per segment) as JSON.",
            show_default=False,
        ),
    ] = None,
    view: Annotated[
        bool,
        typer.Option(
            "--view",
            help='Serve the scene, the groups and the proposed goal to Foxglove over WebSocket while asking (needs pip install "lira-cli[view]").',
            rich_help_panel=VIEW,
        ),
    ] = False,
    force: Annotated[
        bool,
        typer.Option(
            "--force",
            help="Replace an --out file that holds the teacher's answers or is not a task, and a --plan file that is not a plan.",
        ),
    ] = False,
    view_port: Annotated[
        int,
        typer.Option(
            "--view-port", help="Port of the --view server.", rich_help_panel=VIEW, min=1, max=65535
        ),
    ] = 8765,
) -> None:
    """Resolve the task's goals in a new scene, asking the teacher where they are ambiguous."""
    try:
        _query(**locals())
    except LiraError as err:
        if protocol == "jsonl" and err.is_failure and not err.reported:
            # Before the session could start: a program still sees the error and the end.
            for event in (
                {"event": "error", "message": err.message},
                {"event": "done", "questions": 0, "written": None},
            ):
                typer.echo(json.dumps(event))
        raise


def _query(
    task: Path,
    scene: Path,
    feedback: Feedback,
    protocol: Protocol,
    grouping_distance: float,
    grouping_angle: float | None,
    move_tolerance: float | None,
    at: float | None,
    ee: str | None,
    frame: list[str] | None,
    base: str | None,
    no_map: bool,
    out: Path | None,
    dry_run: bool,
    plan: Path | None,
    view: bool,
    force: bool,
    view_port: int,
) -> None:
    from ..model.files import query_lock
    from ..query import QuerySettings

    check_numbers(
        positive={
            "--grouping-distance": grouping_distance,
            "--grouping-angle": grouping_angle,
            "--move-tolerance": move_tolerance,
        },
        non_negative={"--at": at},
    )
    if not dry_run:
        check_output(out or task, "--out" if out else "the task file", [scene])
    if plan is not None:
        check_output(plan, "--plan", [scene, task, *([out] if out else [])])
    if STDOUT in (task, scene):
        msg = "lira query reads the teacher's answers on standard input: give the task and the scene as files, not -"
        raise UsageError(msg)
    if protocol == "jsonl" and STDOUT in (out, plan):
        msg = "--protocol jsonl writes its events on standard output: give --out and --plan a file, not -"
        raise UsageError(msg)
    if not force:
        if out is not None and out != STDOUT and out.is_file() and out.resolve() != task.resolve():
            _refuse_to_replace(out, "--out")
        if plan is not None and plan != STDOUT and plan.is_file():
            _refuse_a_foreign_plan(plan)
    with query_lock(task, out, dry_run=dry_run):
        _run_locked(
            task,
            scene,
            at,
            _spec(ee, None, frame, base),
            protocol,
            no_map,
            out,
            dry_run,
            plan,
            view,
            view_port,
            QuerySettings(grouping_distance, grouping_angle, feedback, move_tolerance),
        )


def _run_locked(
    task: Path,
    scene: Path,
    at: float | None,
    spec: RoleSpec,
    protocol: Protocol,
    no_map: bool,
    out: Path | None,
    dry_run: bool,
    plan: Path | None,
    view: bool,
    view_port: int,
    settings: QuerySettings,
) -> None:
    from ..model import load_model
    from ..query import Session, load_scene
    from .frontends import JsonLines, TextPrompt, Viewing, stdin_stdout
    from .querying import Outputs, run_query

    model = load_model(task)
    the_scene = load_scene(scene, spec, at, model.parameters.max_gap)
    for note in the_scene.notes:
        warning_line(note)
    session = Session(model, the_scene, settings)
    stdin, stdout = stdin_stdout()
    if STDOUT in (out, plan):
        stdout = sys.stderr  # standard output carries the task or the plan: the prompt moves aside
    asking: JsonLines | TextPrompt = (
        JsonLines(stdin, stdout) if protocol == "jsonl" else TextPrompt(stdin, stdout, not no_map)
    )
    front: JsonLines | TextPrompt | Viewing = asking
    outputs = Outputs(
        task, out, dry_run, plan, len(model.history), progress_before=list(model.progress)
    )
    if view:
        from ..view.foxglove import LiveView

        live = LiveView(view_port, model.base_frame)
        note_line(f"view: open {live.address} in Foxglove (Open connection, Foxglove WebSocket)")
        front = Viewing(asking, live, settings.grouping_distance / 2)
    try:
        run_query(session, front, outputs)
    except LiraError as err:
        err.reported = True  # the front end has said it
        raise


ViewGroupingOption = Annotated[
    float,
    typer.Option(
        "--grouping-distance",
        help="Grouping distance (m) of the scene's groups, as in lira query.",
        rich_help_panel=VIEW,
    ),
]


def _view_content(task: Path, scene: Path | None, grouping_distance: float, demos: bool) -> Any:
    from ..model import load_model
    from ..query import QuerySettings, load_scene
    from ..view.content import view_content

    model = load_model(task)
    the_scene = None
    if scene is not None:
        the_scene = load_scene(scene, _spec(None, None, None, None), None, model.parameters.max_gap)
        for note in the_scene.notes:
            warning_line(note)
    return view_content(
        model, the_scene, QuerySettings(grouping_distance), demos=demos, warn=warning_line
    )


@app.command()
def view(
    task: Annotated[Path, typer.Argument(help="Task file.")] = Path("task.json"),
    output: Annotated[
        Path, typer.Option("--output", "-o", help="MCAP file to write, for Foxglove or Lichtblick.")
    ] = Path("view.mcap"),
    scene: Annotated[
        Path | None,
        typer.Option(
            "--scene",
            help="Also draw this scene (JSON scene file or recording): its frames, the groups and the goals lira executes.",
            show_default=False,
        ),
    ] = None,
    demos: Annotated[
        bool,
        typer.Option(
            "--demos",
            help="Replay each demonstration: its recording when still on disk, else the poses the task stores.",
        ),
    ] = False,
    grouping_distance: ViewGroupingOption = 0.04,
) -> None:
    """Write what a task learned (and a scene's groups) as an MCAP file for Foxglove."""
    from ..model.files import replace_atomically
    from ..view.foxglove import sdk, write_view

    sdk()
    check_numbers(positive={"--grouping-distance": grouping_distance}, non_negative={})
    check_output(output, "-o", [task, *([scene] if scene else [])])
    content = _view_content(task, scene, grouping_distance, demos)
    replace_atomically(output, lambda tmp: write_view(content, tmp))
    note_line(
        f"wrote {output}: {len(content.segments)} segments"
        + (f", {len(content.demos)} demonstrations" if content.demos else "")
        + (f", scene {content.scene}" if content.scene else "")
        + "; open it in Foxglove or Lichtblick with a 3D panel"
    )


@app.command()
def plot(
    task: Annotated[Path, typer.Argument(help="Task file.")] = Path("task.json"),
    output: Annotated[
        Path, typer.Option("--output", "-o", help="Figure to write: .svg or .png.")
    ] = Path("figure.svg"),
    scene: Annotated[
        Path | None,
        typer.Option("--scene", help="Also draw this scene's groups.", show_default=False),
    ] = None,
    grouping_distance: ViewGroupingOption = 0.04,
) -> None:
    """Draw a task as a figure: top and side views of paths, frames and candidate goals."""
    from ..model.files import replace_atomically
    from ..view.plot import plot as draw
    from ..view.plot import pyplot

    image_format = output.suffix.lower().lstrip(".")
    if image_format not in ("svg", "png"):
        msg = f"-o {output}: the figure must be a .svg or a .png file"
        raise UsageError(msg)
    pyplot()
    check_numbers(positive={"--grouping-distance": grouping_distance}, non_negative={})
    check_output(output, "-o", [task, *([scene] if scene else [])])
    content = _view_content(task, scene, grouping_distance, demos=True)
    title = task.name + (f" in {Path(content.scene).name}" if content.scene else "")
    replace_atomically(output, lambda tmp: draw(content, tmp, image_format, title))
    valid = sum(1 for s in content.segments for g in s.goals if g.valid)
    note_line(f"wrote {output}: {len(content.segments)} segments, {valid} valid candidate goals")


def _intended(flags: list[str] | None) -> dict[int, list[str]] | None:
    """``SEGMENT=FRAME`` or ``SEGMENT=A+B`` flags as a mapping."""
    if not flags:
        return None
    intended: dict[int, list[str]] = {}
    for flag in flags:
        index, _, frames = flag.partition("=")
        if not index.strip().isdigit() or not frames.strip():
            msg = (
                f"--intended {flag}: expected SEGMENT=FRAME or SEGMENT=A+B, e.g. --intended 2=tray"
            )
            raise UsageError(msg)
        intended[int(index)] = [f.strip() for f in frames.split("+")]
    return intended


@app.command()
def simulate(
    task: Annotated[Path, typer.Argument(help="Task file.")] = Path("task.json"),
    scenes: Annotated[int, typer.Option("--scenes", help="Number of random scenes.", min=1)] = 100,
    seed: Annotated[int, typer.Option("--seed", help="Random seed of the scenes.")] = 0,
    feedback: Annotated[
        Feedback | None,
        typer.Option(
            "--feedback",
            help="The one feedback mode to measure. Default: label, push and move.",
            show_default=False,
        ),
    ] = None,
    intended: Annotated[
        list[str] | None,
        typer.Option(
            "--intended",
            help="The candidate the teacher means: SEGMENT=FRAME or SEGMENT=A+B (repeatable). Other segments: the valid candidate whose goal was nearest its frame's origin when demonstrated.",
            show_default=False,
        ),
    ] = None,
    in_a_row: Annotated[
        bool,
        typer.Option(
            "--in-a-row", help="Query the scenes one after the other, keeping what was taught."
        ),
    ] = False,
    grouping_distance: Annotated[
        float,
        typer.Option(help="A group holds the goals within half this distance (m) of its goal."),
    ] = 0.04,
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON for programs.")] = False,
) -> None:
    """Measure the questions a task needs in random scenes, answered by a truthful teacher."""
    from ..model import load_model
    from ..query import QuerySettings
    from ..study import simulate as run_simulation
    from .render import render_simulation

    check_numbers(positive={"--grouping-distance": grouping_distance})
    model = load_model(task)
    report = run_simulation(
        model,
        str(task),
        scenes=scenes,
        seed=seed,
        modes=[feedback] if feedback else ["label", "push", "move"],
        intended=_intended(intended),
        settings=QuerySettings(grouping_distance=grouping_distance),
        in_a_row=in_a_row,
    )
    if as_json:
        typer.echo(json.dumps(report.as_json(), indent=2))
        return
    render_simulation(stdout_console(), report)


@app.command()
def history(
    task: Annotated[Path, typer.Argument(help="Task file.")] = Path("task.json"),
    undo: Annotated[
        int | None,
        typer.Option(
            "--undo",
            help="Take back answer N (as numbered here) and everything it eliminated; writes TASK.",
            show_default=False,
        ),
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON for programs.")] = False,
) -> None:
    """List the teacher's answers; take one back with --undo N."""
    from ..learn.history import undo as undo_answer
    from ..model import load_model, save_model
    from .render import history_table

    model = load_model(task)
    if undo is not None:
        updated = undo_answer(model, undo)  # refuses an answer that does not exist
        save_model(updated, task)
        entry = model.history[undo - 1]
        back = len(entry.eliminated)
        note_line(
            f"took back answer {undo} ({entry.answer.kind} in segment {entry.segment}, {entry.scene}): "
            f"{back} candidate{'s' if back != 1 else ''} valid again; wrote {task}"
        )
        model = updated
    if as_json:
        typer.echo(
            json.dumps(
                {
                    "task": str(task),
                    "history": [
                        {"number": n, **h.model_dump()}
                        for n, h in enumerate(model.history, start=1)
                    ],
                },
                indent=2,
            )
        )
        return
    console = stdout_console()
    if model.history:
        console.print(history_table(model))
    else:
        console.print(f"{task}: no answers yet")
