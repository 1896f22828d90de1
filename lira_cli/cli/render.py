"""Rich tables and JSON summaries of surveys and task models."""

from __future__ import annotations

import math
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.markup import escape
from rich.table import Table
from rich.tree import Tree

from ..learn.diagnostics import never_separated_warnings
from ..model import Candidate, HistoryEntry, Segment, TaskModel
from ..query.grouping import likeliest_as_demonstrated
from ..study import Report
from ..survey import FrameRow, Survey, TopicRow
from .output import in_flags


def candidate_name(frames: list[str]) -> str:
    """``box1`` or ``left+right`` for a pair."""
    return "+".join(frames)


def _fmt(value: float | None, digits: int = 3) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def _utc(seconds: float | None) -> str:
    if seconds is None:
        return "-"
    return datetime.fromtimestamp(seconds, tz=timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC")


def render_survey(console: Console, survey: Survey) -> None:
    """Topics, TF frames (as a tree) and roles of one recording; no name is ever cut."""
    duration = (
        f"{survey.end - survey.start:.2f} s, {_utc(survey.start)} to {_utc(survey.end)}"
        if survey.start is not None and survey.end is not None
        else "unknown span"
    )
    facts = "".join(
        f", {escape(value)} {key}"
        if key in ("chunks", "storage files")
        else f", {key} {escape(value)}"
        for key, value in survey.container.items()
    )
    console.print(
        f"[bold]{escape(str(survey.path))}[/bold]  {survey.format_name}, {_bytes(survey.size)}{facts}, {duration}",
        highlight=False,
    )
    names = max((len(r.topic) + len(_types(r)) for r in survey.topics), default=0)
    if names + 40 > console.width:
        # Too narrow for a table that keeps every name whole: a block per topic.
        _topic_blocks(console, survey)
    else:
        console.print(_topic_table(survey))
    if survey.frames:
        console.print(_tf_tree(survey))
    roles = survey.roles
    console.print(
        f"roles: end-effector [bold]{escape(roles['ee'] or '?')}[/bold], gripper [bold]{escape(roles['gripper'] or '?')}[/bold], "
        f"base [bold]{escape(roles['base'] or '?')}[/bold], frames: "
        + (escape(", ".join(f"{n} ({s})" for n, s in roles["frames"].items())) or "none")
    )
    for problem in survey.problems:
        console.print(
            f"[yellow]not found[/yellow] {escape(in_flags(problem))}", markup=True, highlight=False
        )
    console.print()


def _types(row: TopicRow) -> str:
    """``sensor_msgs/JointState (cdr)``: the types, and how the messages are serialised."""
    encodings = f" ({', '.join(row.encodings)})" if row.encodings else ""
    return ", ".join(row.types) + encodings


def _role_text(row: TopicRow) -> str:
    return row.role if not row.problem else f"{row.role}: {row.problem}"


def _topic_table(survey: Survey) -> Table:
    table = Table(show_edge=False, pad_edge=False)
    for column in ("topic", "type", "count", "rate Hz", "span s", "role"):
        numeric = column in ("count", "rate Hz", "span s")
        # The names never shrink (the caller checked they fit); the role folds.
        table.add_column(
            column,
            justify="right" if numeric else "left",
            no_wrap=column != "role",
            overflow="fold",
        )
    for row in survey.topics:
        span = None if row.first is None or row.last is None else row.last - row.first
        conns = f" ({row.connections} connections)" if row.connections > 1 else ""
        table.add_row(
            escape(row.topic + conns),
            escape(_types(row)),
            "-" if row.count is None else str(row.count),
            _fmt(row.rate, 1),
            _fmt(span, 2),
            escape(_role_text(row)),
        )
    return table


def _topic_blocks(console: Console, survey: Survey) -> None:
    """Each topic on its own line, whole, and what the table would say under it."""
    for row in survey.topics:
        span = None if row.first is None or row.last is None else row.last - row.first
        conns = f" ({row.connections} connections)" if row.connections > 1 else ""
        console.print(f"[bold]{escape(row.topic)}[/bold]{conns}", soft_wrap=True, highlight=False)
        console.print(f"  {escape(_types(row))}", soft_wrap=True, highlight=False)
        count = "-" if row.count is None else str(row.count)
        console.print(
            f"  {count} message{'' if count == '1' else 's'}, {_fmt(row.rate, 1)} Hz over {_fmt(span, 2)} s; {escape(_role_text(row))}",
            highlight=False,
        )


def _tf_tree(survey: Survey) -> Tree:
    """The TF frames as a tree from their roots, each with its kind, rate and role."""
    span = (
        survey.end - survey.start
        if survey.start is not None and survey.end is not None and survey.end > survey.start
        else None
    )
    children: dict[str | None, list[FrameRow]] = {}
    for frame in survey.frames:
        children.setdefault(frame.parent, []).append(frame)
    known = {f.frame for f in survey.frames}
    tree = Tree("TF frames", guide_style="dim")

    def label(f: FrameRow) -> str:
        if f.static is None:
            kind = "root"
        elif f.static:
            kind = "static"
        else:
            kind = (
                f"{f.samples / span:.1f} Hz" if span and f.samples > 1 else f"{f.samples} samples"
            )
        return f"{escape(f.frame)}  [dim]{kind}[/dim]  {escape(f.role)}"

    def grow(node: Tree, parent: str, depth: int) -> None:
        for child in children.get(parent, []):
            if depth < 64:  # a loop in a broken tree must not recurse forever
                grow(node.add(label(child)), child.frame, depth + 1)

    roots = [f for f in survey.frames if f.parent is None or f.parent not in known]
    for root in roots:
        if root.parent is not None and root.parent not in known:
            node = tree.add(f"{escape(root.parent)}  [dim]root[/dim]")
            grow(node.add(label(root)), root.frame, 1)
        else:
            grow(tree.add(label(root)), root.frame, 1)
    return tree


def _bytes(size: int) -> str:
    for unit, scale in (("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if size >= scale:
            return f"{size / scale:.1f} {unit}"
    return f"{size} B"


def _valid_table(segment: Segment) -> Table:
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
            candidate_name(c.frames), _goal(c), _orientation(c), _fmt(spread, 1), _fmt(rotation, 1)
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
        f"{len(model.segments)} segments"
    )
    console.print("frames: " + ", ".join(model.frames))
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
    if model.history:
        console.print()
        console.print(history_table(model))


def _answer_text(entry: HistoryEntry) -> str:
    answer: str = entry.answer.kind
    if entry.answer.direction is not None:
        answer += " " + " ".join(f"{v:+.2f}" for v in entry.answer.direction)
    if entry.answer.position is not None:
        answer += " " + " ".join(f"{v:.3f}" for v in entry.answer.position)
    return answer


def history_table(model: TaskModel) -> Table:
    """The teacher's answers, numbered from 1 as ``lira history --undo N`` takes them."""
    table = Table(title="history", title_justify="left", show_edge=False, pad_edge=False)
    for column in ("#", "time", "scene", "segment", "proposed", "answer", "eliminated"):
        table.add_column(column, justify="right" if column == "#" else "left")
    for number, entry in enumerate(model.history, start=1):
        eliminated = ", ".join(candidate_name(c) for c in entry.eliminated) or "-"
        if entry.restored:
            eliminated += "; made valid: " + ", ".join(candidate_name(c) for c in entry.restored)
        table.add_row(
            str(number),
            entry.timestamp,
            entry.scene,
            str(entry.segment),
            ", ".join(candidate_name(c) for c in entry.proposed),
            _answer_text(entry),
            eliminated,
        )
    return table


def model_summary(model: TaskModel, path: Path) -> dict[str, Any]:
    """Machine-readable summary for ``lira inspect --json``."""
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
        "history": [h.model_dump() for h in model.history],
    }


def render_simulation(console: Console, report: Report) -> None:
    """Per feedback mode: questions against the floor, the safety columns, the baseline."""
    modes = report.modes
    scenes = len(modes[0].scenes) if modes else 0
    console.print(f"[bold]{report.task}[/bold]  {scenes} random scenes, seed {report.seed}")
    console.print(
        "intended: "
        + ", ".join(f"segment {k} {candidate_name(v)}" for k, v in sorted(report.intended.items()))
    )
    table = Table(show_edge=False, pad_edge=False)
    columns = (
        "feedback",
        "questions mean",
        "median",
        "max",
        "floor",
        "mean/floor",
        "goals > 2 cm off",
        "true frames lost",
        "kinesthetic demos",
    )
    for column in columns:
        table.add_column(column, justify="left" if column == "feedback" else "right")
    for mode in modes:
        s = mode.summary()
        ratio = s["questions_mean"] / s["floor_mean"] if s["floor_mean"] else None
        table.add_row(
            s["feedback"],
            f"{s['questions_mean']:.2f}",
            f"{s['questions_median']:g}",
            str(s["questions_max"]),
            f"{s['floor_mean']:.2f}",
            _fmt(ratio, 2),
            str(s["wrong_goals"]),
            str(s["true_frames_eliminated"]),
            f"{s['kinesthetic_mean']:.2f}",
        )
    console.print(table)
    failed = sum(m.summary()["failed"] for m in modes)
    if failed:
        console.print(f"[yellow]{failed} scene queries ended early (no candidate left)[/yellow]")
