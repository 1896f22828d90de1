"""``lira learn``: demonstrations in, a task file out."""

from __future__ import annotations

import json
import shlex
from contextlib import AbstractContextManager, nullcontext
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from ..errors import UsageError, plural
from ..parallel import default_workers
from .options import (
    LEARNING,
    STDOUT,
    TASK_FILE,
    BaseOption,
    EeOption,
    FrameOption,
    GripperOption,
    WorkersOption,
    check_numbers,
    check_output,
    given,
    listing,
    refuse_to_replace,
    role_spec,
)
from .output import note_line, read_progress, warning_line

if TYPE_CHECKING:
    from ..model import TaskModel


def _threshold(help_text: str) -> Any:
    """A learning threshold: None unless given, the default read from the settings."""
    return typer.Option(help=help_text, rich_help_panel=LEARNING, show_default=False)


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
        _threshold(
            "Absolute width (m) below which the gripper is closed; give with --open-above. Default: automatic (a fall of {width_change_percent}% of the observed width range below the widest since the last event)."
        ),
    ] = None,
    open_above: Annotated[
        float | None,
        _threshold("Absolute width (m) above which the gripper is open; give with --closed-below."),
    ] = None,
    min_dwell: Annotated[
        float | None,
        _threshold(
            "Seconds a gripper state must last to count as an event. \\[default: {min_dwell}, or the --into task's]"
        ),
    ] = None,
    min_displacement: Annotated[
        float | None,
        _threshold(
            "A trailing segment whose end-effector moves less (m) is dropped. \\[default: {min_displacement}, or the --into task's]"
        ),
    ] = None,
    manipulation_distance: Annotated[
        float | None,
        _threshold(
            "A frame within this distance (m) of its start pose relative to the closed gripper is being carried. \\[default: {manipulation_distance}, or the --into task's]"
        ),
    ] = None,
    variance_tolerance: Annotated[
        float | None,
        _threshold(
            "Keep candidates within this much (m²) of the segment's lowest variance. \\[default: {variance_tolerance}, or the --into task's]"
        ),
    ] = None,
    max_gap: Annotated[
        float | None,
        _threshold(
            "Longest stretch without samples (s) that interpolation may bridge. \\[default: {max_gap}, or the --into task's]"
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

    count = default_workers(demos) if workers is None else workers if workers > 1 else 0
    # Hashing every file takes as long as the imports below: do both at once (when worker
    # processes read the recordings, lira hashes them while it waits for them instead).
    fingerprints = Fingerprints([d for d in demos if d.exists()], helper=not count)
    from ..demo.settings import Settings
    from ..learn.reading import start_reading

    thresholds = given(
        closed_below=closed_below,
        open_above=open_above,
        min_dwell=min_dwell,
        min_displacement=min_displacement,
        manipulation_distance=manipulation_distance,
        variance_tolerance=variance_tolerance,
        max_gap=max_gap,
    )
    target = output or into or TASK_FILE
    _check(demos, thresholds, target, output, into, force=force, as_json=as_json)
    settings = Settings(**thresholds, pairs=pairs)
    spec = role_spec(ee, gripper, frame, base)
    # Worker processes read while this one imports the rest (a task to add to may change
    # the settings the reading needs: then they start once it is loaded).
    ahead = start_reading(demos, spec, settings.max_gap, count) if count and into is None else None
    try:
        from ..learn.pipeline import learn as learn_task
        from ..model import load_model, save_model

        with _into_lock(into if target == into else None):
            model_in = load_model(into) if into is not None else None
            with read_progress() as progress:
                model = learn_task(
                    demos,
                    spec,
                    settings,
                    into=model_in,
                    given=frozenset(thresholds),
                    force=force,
                    workers=count,
                    warn=warning_line,
                    progress=progress,
                    fingerprints=fingerprints,
                    ahead=ahead,
                )
            save_model(model, target)
    finally:
        if ahead is not None:
            ahead.close()
    if as_json:
        typer.echo(json.dumps(summary(model, target), indent=2))
        return
    note_line(
        f"wrote {'the task to standard output' if target == STDOUT else target}: "
        f"{plural(len(model.segments), 'segment')} from {plural(len(model.demonstrations), 'demonstration')}, "
        f"{resolved(model)} resolved, frames {listing(model.frames)}; "
        f"see 'lira inspect {shlex.quote(str(target))}'"
    )


def _check(
    demos: list[Path],
    thresholds: dict[str, float],
    target: Path,
    output: Path | None,
    into: Path | None,
    *,
    force: bool,
    as_json: bool,
) -> None:
    """Refuse bad flags and paths before anything is read."""
    from ..recording.registry import check_recording_path

    check_numbers(
        positive={_flag(n): v for n, v in thresholds.items() if n in POSITIVE},
        non_negative={_flag(n): v for n, v in thresholds.items() if n not in POSITIVE},
    )
    for demo in demos:
        check_recording_path(demo)
    if as_json and target == STDOUT:
        msg = "-o - writes the task on standard output, and --json its summary: give -o a file, or leave out --json"
        raise UsageError(msg)
    check_output(target, "-o" if output else "--into" if into else "the task file", demos)
    if into is None and not force and target != STDOUT and target.is_file():
        refuse_to_replace(target)


def _into_lock(task: Path | None) -> AbstractContextManager[None]:
    """The lock on an --into task written in place (a query of it may be running)."""
    from ..model.files import locked

    if task is None:
        return nullcontext()
    return locked(task, doing="changed", fix="finish that one first (a query of it?)")


#: Thresholds that must be greater than 0 (the others must not be negative).
POSITIVE = frozenset({"manipulation_distance", "max_gap"})


def _flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def resolved(model: TaskModel) -> int:
    """Segments with one valid candidate left."""
    return sum(1 for s in model.segments if len(s.valid()) == 1)


def summary(model: TaskModel, target: Path) -> dict[str, Any]:
    """What ``lira learn --json`` prints."""
    return {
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
        "resolved": resolved(model),
    }
