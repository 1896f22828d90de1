"""The figure of a task (``lira plot``): per segment a top view and a side view, drawn with matplotlib.

matplotlib is an optional extra (``pip install "lira-cli[plot]"``). Made to
go into a paper as it comes out: 7 inches wide (a two-column figure), a row
of two views per segment on shared axes, 8 pt text, PNG at 300 dpi or SVG.
Each row draws that segment only: the frames where the segment meets them,
its candidate goals, its groups, and each demonstration's path during the
segment (each demonstration its own colour and line style). Labels of points
that coincide are merged and every label is moved to where it overlaps no
other label or mark; every mark is in the legend. Every valid candidate's
goal is one marker in each view, with the SVG id
``valid-top-s<segment>-c<index>`` (``-side-`` in the side view), so a figure
can be checked or styled by id.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import optional_module
from .content import SegmentView, ViewContent

INSTALL = 'pip install "lira-cli[plot]"'
#: Inches: the width of a two-column figure; the height of a segment's row.
WIDTH, ROW = 7.0, 2.3
#: Dots per inch of a PNG: 2100 pixels wide.
DPI = 300
FONT = 8.0
LABEL_FONT = 6.0
VALID, EXECUTED = "#1f77b4", "#d62728"
DEMO_STYLES = [("#555555", "-"), ("#b07aa1", "--"), ("#59a14f", ":"), ("#edc948", "-.")]
#: Labels of points closer than this share of the axis span are merged.
MERGE = 0.02
#: Labels of one colour whose marks are closer than this (pixels) are merged too.
NEAR = 30
#: At most this many labels a view (frames first, then valid goals by rank, then the rest).
MAX_LABELS = 30
#: Where a label may sit around its point (points), tried in order.
OFFSETS = [(5.0, 3.0), (5.0, -3.0), (-5.0, 3.0), (-5.0, -3.0), (0.0, 8.0), (0.0, -8.0)] + [
    (round(r * np.cos(t), 1), round(r * np.sin(t), 1))
    for r in (12, 18, 26, 36, 48, 62)
    for t in np.linspace(0, 2 * np.pi, 16, endpoint=False)
]
NOTE = (
    "Demonstration paths are drawn as recorded: they end where the objects stood in the "
    "demonstrations, not in this scene."
)


def pyplot() -> Any:
    """matplotlib's pyplot on the Agg backend, or a clear error naming the command that installs it."""
    matplotlib = optional_module("matplotlib", "lira plot needs matplotlib", INSTALL)
    matplotlib.use("Agg")
    return importlib.import_module("matplotlib.pyplot")


@dataclass
class _Label:
    x: float
    y: float
    words: list[str]
    color: str
    #: Lower is labelled first; past :data:`MAX_LABELS`, labels are left out.
    order: int = 0


def title(content: ViewContent, task: str) -> str:
    """What the figure shows, in words."""
    demos = len(content.demos)
    said = f"Candidate goals of {task} ({len(content.segments)} segments"
    said += f" learned from {demos} demonstration{'s' if demos != 1 else ''})"
    if content.scene is not None:
        return said + f", projected into the scene {Path(content.scene).stem}"
    return said + ", as in the first demonstration"


def plot(content: ViewContent, path: Path, image_format: str, task: str) -> None:
    """Draw the figure of ``content`` (the task named ``task``) into ``path`` as ``svg`` or ``png``."""
    plt = pyplot()
    drawn = figure_of(content, task)
    # The same figure from the same task, byte for byte: no date, SVG ids from a fixed salt.
    metadata = {"Date": None} if image_format == "svg" else {}
    with plt.rc_context({"svg.hashsalt": "lira"}):
        drawn.savefig(path, format=image_format, dpi=DPI, metadata=metadata)
    plt.close(drawn)


def figure_of(content: ViewContent, task: str) -> Any:
    """The matplotlib figure of ``content``, every label placed (the caller closes it)."""
    plt = pyplot()
    rows = max(len(content.segments), 1)
    note = content.scene is not None and bool(content.demos)
    height = 0.45 + ROW * rows
    style = {"font.size": FONT, "axes.titlesize": FONT, "legend.fontsize": FONT - 1}
    with plt.rc_context(style):
        figure, axes = plt.subplots(rows, 2, figsize=(WIDTH, height), dpi=DPI, squeeze=False)
        placed = []
        for k, segment in enumerate(content.segments):
            for column, (b, view) in enumerate(((1, "top"), (2, "side"))):
                ax = axes[k][column]
                placed.append((ax, _draw(ax, content, segment, b, view)))
                ax.set_ylabel("y (m)" if view == "top" else "z (m)")
                ax.set_title(f"segment {segment.index} ({segment.action}), {view} view")
                ax.set_aspect("equal", adjustable="datalim")
                ax.grid(True, linewidth=0.3, color="0.85")
                ax.margins(0.1)
        for column in range(2):
            axes[-1][column].set_xlabel(f"x (m), {content.base} frame")
        handles = {}
        for row in axes:
            for ax in row:
                handles.update(dict(zip(*reversed(ax.get_legend_handles_labels()), strict=True)))
        legend_height = 0.15 + 0.15 * ((len(handles) + 1) // 2) + (0.2 if note else 0.0)
        height += legend_height
        figure.set_size_inches(WIDTH, height)
        figure.legend(handles.values(), handles.keys(), loc="lower center", ncol=2, frameon=False)
        figure.suptitle(title(content, task), fontsize=FONT + 1)
        if note:
            figure.text(0.5, (legend_height - 0.08) / height, NOTE, ha="center",
                        fontsize=FONT - 1.5, style="italic", color="0.3")  # fmt: skip
        figure.tight_layout(rect=(0, legend_height / height, 1, 1 - 0.3 / height))
        figure.canvas.draw()  # the final limits, so labels are placed where they end up
        for ax, labels in placed:
            _place(figure, ax, labels)
    return figure


def _add(
    labels: dict[tuple[str, int, int], _Label],
    x: float,
    y: float,
    words: str,
    color: str,
    span: float,
    order: int,
) -> None:
    """A label at (x, y), merged into one of its colour in the same cell of the axis span."""
    key = (color, round(x / (MERGE * span)), round(y / (MERGE * span)))
    label = labels.setdefault(key, _Label(x, y, [], color, order))
    if words not in label.words:
        label.words.append(words)
    label.order = min(label.order, order)


def _draw(ax: Any, content: ViewContent, segment: SegmentView, b: int, view: str) -> list[_Label]:
    """Every mark of one segment in one view; the labels asked for."""
    a = 0
    points = [np.zeros(3), *(p[:3, 3] for p in segment.frames.values())]
    points += [g.position for g in segment.goals]
    every = np.array(points)
    span = float(max(np.ptp(every[:, a]), np.ptp(every[:, b]), 0.1))
    labels: dict[tuple[str, int, int], _Label] = {}
    for d, demo in enumerate(content.demos):
        colour, style = DEMO_STYLES[d % len(DEMO_STYLES)]
        during = demo.segment_of == segment.index
        ee = demo.ee[during, :3, 3]
        ax.plot(ee[:, a], ee[:, b], color=colour, linestyle=style, linewidth=0.9,
                label=f"demonstration {d + 1}: gripper path in the segment")  # fmt: skip
        for time, kind, position in demo.events:
            if not (during.any() and demo.times[during][0] <= time <= demo.times[during][-1]):
                continue
            ax.plot(position[a], position[b], marker="v" if kind == "grasp" else "^",
                    color=colour, markersize=4, linestyle="none")  # fmt: skip
            ax.plot([], [], marker="v" if kind == "grasp" else "^", color="0.2", markersize=4,
                    linestyle="none", label=f"{kind} (in its path's colour)")  # fmt: skip
    for name, pose in segment.frames.items():
        ax.plot(pose[a, 3], pose[b, 3], marker="s", color="black", markersize=3.5,
                linestyle="none", label="frame (object or base)")  # fmt: skip
        _add(labels, pose[a, 3], pose[b, 3], name, "black", span, 0)
    for goal in segment.goals:
        p, name = goal.position, "+".join(goal.frames)
        if goal.valid:
            ax.plot(p[a], p[b], marker="o", color=VALID, markersize=4.5, linestyle="none",
                    gid=f"valid-{view}-s{segment.index}-c{goal.index}",
                    label="valid goal (#rank: lowest spread first)")  # fmt: skip
            _add(labels, p[a], p[b], f"#{goal.rank} {name}", VALID, span, goal.rank or 0)
        else:
            ax.plot(p[a], p[b], marker="x", color="0.55", markersize=3.5, linestyle="none",
                    label="eliminated goal (label: frame, why)")  # fmt: skip
            why = f"{name} ({goal.reason or 'eliminated'})"
            _add(labels, p[a], p[b], why, "0.4", span, 100_000 + goal.index)
    _groups(ax, content, segment, a, b)
    return list(labels.values())


def _groups(ax: Any, content: ViewContent, segment: SegmentView, a: int, b: int) -> None:
    patches = importlib.import_module("matplotlib.patches")
    for group in segment.groups:
        solid = group.proposed
        ax.add_patch(
            patches.Circle(
                (group.position[a], group.position[b]), content.radius, fill=False,
                edgecolor=EXECUTED if solid else "#ff7f0e", linestyle="-" if solid else "--",
                linewidth=0.9,
            )
        )  # fmt: skip
        ax.plot([], [], color=EXECUTED if solid else "#ff7f0e", linestyle="-" if solid else "--",
                linewidth=0.9, label="group proposed first (circle: grouping radius)" if solid
                else "other group (circle: grouping radius)")  # fmt: skip
    if segment.executed is not None:
        p = segment.executed[0]
        ax.plot(p[a], p[b], marker="*", color=EXECUTED, markersize=8, markeredgecolor="black",
                markeredgewidth=0.4, linestyle="none", label="goal lira executes")  # fmt: skip


def _merged(ax: Any, labels: list[_Label]) -> list[tuple[_Label, tuple[float, float]]]:
    """Labels of one colour whose marks are within :data:`NEAR` pixels, as one; with their mark."""
    clusters: list[tuple[_Label, tuple[float, float]]] = []
    for label in sorted(labels, key=lambda lb: lb.order):
        x, y = (float(v) for v in ax.transData.transform((label.x, label.y)))
        for merged, (mx, my) in clusters:
            if merged.color == label.color and abs(mx - x) < NEAR and abs(my - y) < NEAR:
                merged.words += [w for w in label.words if w not in merged.words]
                break
        else:
            if len(clusters) < MAX_LABELS:
                copy = _Label(label.x, label.y, list(label.words), label.color, label.order)
                clusters.append((copy, (x, y)))
    return clusters


def _place(figure: Any, ax: Any, labels: list[_Label]) -> None:
    """Each label where it overlaps no label or mark placed before, inside the axes."""
    transforms = importlib.import_module("matplotlib.transforms")
    renderer = figure.canvas.get_renderer()
    inside = ax.get_window_extent(renderer)
    clusters = _merged(ax, labels)
    marks = [transforms.Bbox.from_extents(x - 10, y - 10, x + 10, y + 10) for _, (x, y) in clusters]
    taken: list[Any] = list(marks)
    for (label, _), own in sorted(zip(clusters, marks, strict=True), key=lambda c: c[0][1]):
        lines = label.words[:5] + (
            [f"+{len(label.words) - 5} more"] if len(label.words) > 5 else []
        )
        words = "\n".join(lines)
        best: tuple[int, tuple[float, float]] | None = None
        for offset in OFFSETS:
            text = _annotate(ax, words, label, offset)
            box = _extent(text, renderer)
            within = inside.contains(box.x0, box.y0) and inside.contains(box.x1, box.y1)
            hits = sum(1 for o in taken if o is not own and box.overlaps(o)) + (
                0 if within else 100
            )
            if hits == 0:
                taken.append(box)
                break
            text.remove()
            if best is None or hits < best[0]:
                best = (hits, offset)
        else:
            assert best is not None
            taken.append(_extent(_annotate(ax, words, label, best[1]), renderer))


def _annotate(ax: Any, words: str, label: _Label, offset: tuple[float, float]) -> Any:
    dx, dy = offset
    far = abs(dx) + abs(dy) > 24
    return ax.annotate(
        words, (label.x, label.y), xytext=offset, textcoords="offset points",
        fontsize=LABEL_FONT, color=label.color,
        ha="left" if dx > 0 else "right" if dx < 0 else "center", va="bottom" if dy >= 0 else "top",
        arrowprops={"arrowstyle": "-", "color": "0.6", "linewidth": 0.4} if far else None,
    )  # fmt: skip


def _extent(annotation: Any, renderer: Any) -> Any:
    """Where a label's text is (without its leader line), a little padded."""
    text = importlib.import_module("matplotlib.text")
    annotation.update_positions(renderer)
    return text.Text.get_window_extent(annotation, renderer).padded(3)
