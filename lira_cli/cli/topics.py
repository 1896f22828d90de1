"""``lira topics``: what a recording holds and the role lira gives each topic."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from ..parallel import default_workers
from .options import (
    BaseOption,
    EeOption,
    FrameOption,
    GripperOption,
    JsonOption,
    WorkersOption,
    role_spec,
)
from .output import in_flags, read_progress, stdout_console, warning_line


def topics(
    recordings: Annotated[
        list[Path], typer.Argument(help="Recordings to describe.", show_default=False)
    ],
    as_json: JsonOption = False,
    ee: EeOption = None,
    gripper: GripperOption = None,
    frame: FrameOption = None,
    base: BaseOption = None,
    workers: WorkersOption = None,
) -> None:
    """Show the topics and TF frames of recordings and the role lira gives each."""
    from ..survey import survey, survey_each
    from .render import render_survey

    spec = role_spec(ee, gripper, frame, base)
    count = workers if workers is not None else default_workers(recordings)
    if count > 1 and len(recordings) > 1:
        surveys = survey_each(recordings, spec, count)
    else:
        with read_progress() as progress:
            surveys = [survey(path, spec, progress(path)) for path in recordings]
    for warning in (w for s in surveys for w in s.warnings):
        warning_line(warning)
    if as_json:
        described = [s.as_json() for s in surveys]
        for entry in described:
            entry["problems"] = [in_flags(p) for p in entry["problems"]]
            entry["warnings"] = [in_flags(w) for w in entry["warnings"]]
        typer.echo(json.dumps({"recordings": described}, indent=2))
        return
    console = stdout_console()
    for s in surveys:
        render_survey(console, s)
