"""How lira names and formats things in tables: the survey of a recording (``lira topics``)
and the teacher's answers (``lira history``, ``lira inspect``)."""

from __future__ import annotations

from collections.abc import Sequence
from datetime import datetime, timezone
from typing import TYPE_CHECKING

from ..errors import plural
from .output import in_flags

# rich is imported by the functions that draw: the commands start without it.
if TYPE_CHECKING:
    from rich.console import Console
    from rich.table import Table
    from rich.tree import Tree

    from ..model import HistoryEntry, TaskModel
    from ..survey import FrameRow, Survey, TopicRow


def candidate_name(frames: Sequence[str]) -> str:
    """``box1`` or ``left+right`` for a pair."""
    return "+".join(frames)


def group_names(group: Sequence[Sequence[str]]) -> str:
    """The candidates of a group, in one order wherever a group is shown (by name)."""
    return ", ".join(sorted(candidate_name(c) for c in group))


def fmt(value: float | None, digits: int = 3) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def _utc(seconds: float | None) -> str:
    if seconds is None:
        return "-"
    return datetime.fromtimestamp(seconds, tz=timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC")


def render_survey(console: Console, survey: Survey) -> None:
    """Topics, TF frames (as a tree) and roles of one recording; no name is ever cut."""
    from rich.markup import escape

    duration = (
        [f"{survey.end - survey.start:.2f} s", f"{_utc(survey.start)} to {_utc(survey.end)}"]
        if survey.start is not None and survey.end is not None
        else ["unknown span"]
    )
    facts = [
        f"{value} {key.removesuffix('s') if value == 1 else key}"
        if isinstance(value, int)
        else f"{key} {value}"
        for key, value in survey.container.items()
    ]
    if survey.messages is not None:
        facts.append(plural(survey.messages, "message"))
    _fields_line(
        console, str(survey.path), [survey.format_name, _bytes(survey.size), *facts, *duration]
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


def _fields_line(console: Console, head: str, fields: list[str]) -> None:
    """``head  field, field, ...`` (the head in bold) on one line when it fits the console,
    else broken between fields (the next line indented), never inside one: a time stays whole."""
    from rich.cells import cell_len
    from rich.text import Text

    lines = [Text(head, style="bold")]
    for k, field in enumerate(fields):
        piece = ("  " if k == 0 else ", ") + field
        comma = 1 if k + 1 < len(fields) else 0  # room for the comma if the line breaks after it
        if lines[-1].cell_len + cell_len(piece) + comma > console.width:
            if k > 0:
                lines[-1].append(",")
            lines.append(Text("  " + field))
        else:
            lines[-1].append(piece)
    for line in lines:
        console.print(line, soft_wrap=True, highlight=False)


def _types(row: TopicRow) -> str:
    """``sensor_msgs/JointState (cdr)``: the types, and how the messages are serialised."""
    encodings = f" ({', '.join(row.encodings)})" if row.encodings else ""
    return ", ".join(row.types) + encodings


def _role_text(row: TopicRow) -> str:
    return row.role if not row.problem else f"{row.role}: {row.problem}"


def _topic_table(survey: Survey) -> Table:
    from rich.markup import escape
    from rich.table import Table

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
            fmt(row.rate, 1),
            fmt(span, 2),
            escape(_role_text(row)),
        )
    return table


def _topic_blocks(console: Console, survey: Survey) -> None:
    """Each topic on its own line, whole, and what the table would say under it."""
    from rich.markup import escape

    for row in survey.topics:
        span = None if row.first is None or row.last is None else row.last - row.first
        conns = f" ({row.connections} connections)" if row.connections > 1 else ""
        console.print(f"[bold]{escape(row.topic)}[/bold]{conns}", soft_wrap=True, highlight=False)
        console.print(f"  {escape(_types(row))}", soft_wrap=True, highlight=False)
        count = "-" if row.count is None else str(row.count)
        console.print(
            f"  {count} message{'' if count == '1' else 's'}, {fmt(row.rate, 1)} Hz over {fmt(span, 2)} s; {escape(_role_text(row))}",
            highlight=False,
        )


def _tf_tree(survey: Survey) -> Tree:
    """The TF frames as a tree from their roots, each with its kind, rate and role."""
    from rich.markup import escape
    from rich.tree import Tree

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


def _answer_text(entry: HistoryEntry) -> str:
    answer: str = entry.answer.kind
    if entry.answer.direction is not None:
        answer += " " + " ".join(f"{v:+.2f}" for v in entry.answer.direction)
    if entry.answer.position is not None:
        answer += " " + " ".join(f"{v:.3f}" for v in entry.answer.position)
    return answer


def rule_numbers(model: TaskModel) -> dict[int, int]:
    """Rule id to the number of the answer that asked it (as ``lira history`` numbers them)."""
    return {h.rule.id: n for n, h in enumerate(model.history, start=1) if h.rule is not None}


def rule_text(entry: HistoryEntry) -> str:
    """``rule released-on: box_2, box_4, box_6 (the goal on ...)``."""
    assert entry.rule is not None
    names = ", ".join(candidate_name(s.frames) for s in entry.rule.segments)
    return f"rule {entry.rule.relation}: {names} ({entry.rule.description})"


def history_table(model: TaskModel) -> Table:
    """The teacher's answers, numbered from 1 as ``lira history --undo N`` takes them; a
    rule question is one row (segments, the candidates it named, confirmed or refused), and
    each yes given through it says which."""
    from rich.table import Table

    table = Table(title="history", title_justify="left", show_edge=False, pad_edge=False)
    for column in ("#", "time", "scene", "segment", "proposed", "answer", "eliminated"):
        table.add_column(column, justify="right" if column == "#" else "left")
    numbers = rule_numbers(model)
    for number, entry in enumerate(model.history, start=1):
        eliminated = group_names(entry.eliminated) or "-"
        if entry.restored:
            eliminated += "; made valid: " + group_names(entry.restored)
        segment, proposed, answer = (
            str(entry.segment),
            group_names(entry.proposed),
            _answer_text(entry),
        )
        if entry.rule is not None:
            segment = ", ".join(str(s.segment) for s in entry.rule.segments)
            proposed = rule_text(entry)
            answer += " (rule confirmed)" if entry.answer.kind == "yes" else " (rule refused)"
        elif entry.by_rule is not None:
            answer += f" (through the rule of answer {numbers.get(entry.by_rule, '?')})"
        if entry.sent is not None:
            answer += " (on the robot, at {:.3f} {:.3f} {:.3f})".format(*entry.sent.position)
        table.add_row(
            str(number), entry.timestamp, entry.scene, segment, proposed, answer, eliminated
        )
    return table
