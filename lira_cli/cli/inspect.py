"""``lira inspect``: what a task learned, per segment, as tables or JSON."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from ..errors import plural
from .options import TASK_FILE, TaskArgument
from .output import stdout_console
from .render import candidate_name, fmt, history_table

if TYPE_CHECKING:
    from rich.console import Console
    from rich.table import Table

    from ..model import Candidate, Segment, TaskModel


def inspect(
    task: TaskArgument = TASK_FILE,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print a JSON summary for programs.")
    ] = False,
) -> None:
    """Show what a task model has learned: per segment, valid and eliminated candidates."""
    from ..model import load_model

    model = load_model(task)
    if as_json:
        typer.echo(json.dumps(model_summary(model, task), indent=2))
        return
    render_model(stdout_console(), model, task)


def _valid_table(segment: Segment) -> Table:
    from rich.table import Table

    table = Table(show_edge=False, pad_edge=False)
    columns = (
        "candidate",
        "goal in frame x y z (m)",
        "orientation r p y (°)",
        "spread (mm)",
        "rot. spread (°)",
    )
    for column in columns:
        table.add_column(column, justify="left" if column == "candidate" else "right")
    for c in segment.valid():
        spread = None if c.variance is None else 1000.0 * math.sqrt(c.variance)
        rotation = None if c.rotation_spread is None else math.degrees(c.rotation_spread)
        table.add_row(
            candidate_name(c.frames), _goal(c), _orientation(c), fmt(spread, 1), fmt(rotation, 1)
        )
    return table


def _goal(c: Candidate) -> str:
    x, y, z = c.relative_goal.position
    if len(c.frames) == 2:
        return f"{x:.2f}·|ab| {y:+.3f} {z:+.3f}"
    return f"{x:+.3f} {y:+.3f} {z:+.3f}"


def _orientation(c: Candidate) -> str:
    """Roll, pitch and yaw (fixed axes x, y, z) of the goal in its frame, in degrees."""
    x, y, z, w = c.relative_goal.orientation
    norm = math.sqrt(x * x + y * y + z * z + w * w) or 1.0
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return " ".join(f"{math.degrees(a):+.0f}" for a in (roll, pitch, yaw))


def render_model(console: Console, model: TaskModel, path: Path) -> None:
    """Per segment: the action, valid candidates with variance, priors, and eliminations with reasons."""
    console.print(
        f"[bold]{path}[/bold]  base frame [bold]{model.base_frame}[/bold], "
        f"{len(model.demonstrations)} demonstration{'s' if len(model.demonstrations) != 1 else ''}, "
        f"{plural(len(model.segments), 'segment')}"
    )
    console.print("frames: " + ", ".join(model.frames))
    from ..learn.diagnostics import never_separated_warnings
    from ..query.grouping import likeliest_as_demonstrated

    likeliest = likeliest_as_demonstrated(model)
    for warning in never_separated_warnings(model.demonstrations, model.segments):
        console.print(f"[yellow]warning[/yellow] {warning}")
    for demo in model.demonstrations:
        events = ", ".join(f"{e.kind} at {e.time:.2f} s" for e in demo.events)
        console.print(
            f"  demonstration {demo.source} ({demo.format}, duration {demo.duration:.2f} s): {events}"
        )
    for segment in model.segments:
        valid = segment.valid()
        state = "gripper closed" if segment.gripper_closed else "gripper open"
        verdict = (
            "[green]resolved[/green]"
            if len(valid) == 1
            else (
                "[red]no valid candidate[/red]"
                if not valid
                else f"[yellow]{len(valid)} candidates[/yellow]"
            )
        )
        console.print()
        console.print(
            f"[bold]segment {segment.index}[/bold]: ends with {segment.action_at_end} ({state}, "
            f"mean duration {segment.duration:.2f} s), {verdict}"
        )
        for prior in segment.priors:
            console.print(f"  prior {prior.name}: {prior.detail}")
        if len(valid) > 1 and segment.index in likeliest:
            frames, distance = likeliest[segment.index]
            console.print(
                f"  proposed first where the frames are as demonstrated: {candidate_name(frames)} "
                f"(its goal is {100 * distance:.0f} cm from its frame's origin; goals near their "
                "frame's origin are asked about first)"
            )
        if valid:
            console.print(_valid_table(segment))
        eliminated = [c for c in segment.candidates if c.status == "eliminated"]
        if eliminated:
            by_reason: dict[str, list[str]] = {}
            for c in eliminated:
                by_reason.setdefault(c.reason or "?", []).append(candidate_name(c.frames))
            for reason, names in by_reason.items():
                console.print(f"  eliminated ({reason}): {', '.join(names)}")
    _print_rules(console, model)
    if model.history:
        console.print()
        console.print(history_table(model))


def _print_rules(console: Console, model: TaskModel) -> None:
    """One line per rule the teacher answered."""
    rules = rules_summary(model)
    if rules:
        console.print()
    for rule in rules:
        state = "confirmed" if rule["confirmed"] else "refused"
        segments = ", ".join(str(s["segment"]) for s in rule["segments"])
        named = ", ".join(candidate_name(s["frames"]) for s in rule["segments"])
        console.print(
            f"rule {rule['id']} ({rule['relation']}), {state} in {rule['scene']} "
            f"(answer {rule['answer']}): segments {segments}: {rule['description']}: {named}",
            markup=False,
        )


def rules_summary(model: TaskModel) -> list[dict[str, Any]]:
    """The rules the teacher answered: confirmed ones are facts of the task (they settle
    their segments wherever they pick one group), refused ones are not asked again."""
    return [
        {
            "id": h.rule.id,
            "answer": number,
            "confirmed": h.answer.kind == "yes",
            "scene": h.scene,
            "relation": h.rule.relation,
            "description": h.rule.description,
            "segments": [{"segment": s.segment, "frames": s.frames} for s in h.rule.segments],
        }
        for number, h in enumerate(model.history, start=1)
        if h.rule is not None
    ]


def model_summary(model: TaskModel, path: Path) -> dict[str, Any]:
    """Machine-readable summary for ``lira inspect --json``."""
    from ..learn.diagnostics import never_separated_warnings
    from ..query.grouping import likeliest_as_demonstrated

    likeliest = likeliest_as_demonstrated(model)
    return {
        "warnings": never_separated_warnings(model.demonstrations, model.segments),
        "task": str(path),
        "schema_version": model.schema_version,
        "base_frame": model.base_frame,
        "frames": model.frames,
        "parameters": model.parameters.model_dump(),
        "demonstrations": [
            {
                "source": d.source,
                "format": d.format,
                "duration": d.duration,
                "events": [e.model_dump() for e in d.events],
            }
            for d in model.demonstrations
        ],
        "segments": [
            {
                "index": s.index,
                "action_at_end": s.action_at_end,
                "gripper_closed": s.gripper_closed,
                "resolved": len(s.valid()) == 1,
                "proposed_first": (
                    {
                        "frames": likeliest[s.index][0],
                        "origin_distance": likeliest[s.index][1],
                    }
                    if len(s.valid()) > 1 and s.index in likeliest
                    else None
                ),
                "priors": [p.model_dump() for p in s.priors],
                "valid": [
                    {
                        "frames": c.frames,
                        "name": candidate_name(c.frames),
                        "relative_goal": c.relative_goal.model_dump(),
                        "variance": c.variance,
                        "rotation_spread": c.rotation_spread,
                    }
                    for c in s.valid()
                ],
                "eliminated": [
                    {"frames": c.frames, "name": candidate_name(c.frames), "reason": c.reason}
                    for c in s.candidates
                    if c.status == "eliminated"
                ],
            }
            for s in model.segments
        ],
        "rules": rules_summary(model),
        "history": [h.model_dump() for h in model.history],
    }
