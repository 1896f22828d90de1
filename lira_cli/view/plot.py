"""The figure of a task (``lira plot``): a top view and a side view, drawn with matplotlib.

matplotlib is an optional extra (``pip install "lira-cli[plot]"``). Made to
go into a paper as it comes out: 7 x 3.6 inches (a two-column figure), 8 pt
text, PNG at 300 dpi or SVG; every mark in the legend; each demonstration
its own colour and line style; labels of points that coincide merged, and
every label moved to where it overlaps no other. Every valid candidate's goal
is one marker in each view, with the SVG id ``valid-top-s<segment>-c<index>``
(``-side-`` in the side view), so a figure can be checked or styled by id.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import UsageError
from .content import ViewContent

INSTALL = 'pip install "lira-cli[plot]"'
#: Inches (a two-column figure), and dots per inch for PNG: 2100 x 1080 pixels.
SIZE = (7.0, 3.6)
DPI = 300
FONT = 8.0
LABEL_FONT = 6.0
SEGMENT_COLORS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#8c564b", "#e377c2"]
DEMO_STYLES = [("#555555", "-"), ("#b07aa1", "--"), ("#59a14f", ":"), ("#edc948", "-.")]
#: Labels of points closer than this share of the axis span are merged.
MERGE = 0.02
#: Where a label may sit around its point (points), tried in order.
OFFSETS = [(5, 3), (5, -3), (-5, 3), (-5, -3), (0, 8), (0, -8),
           *((dx * r, dy * r) for r in (14, 24, 36, 50) for dx, dy in ((1, 1), (-1, 1), (1, -1), (-1, -1), (0, 1.3), (0, -1.3), (1.5, 0), (-1.5, 0)))]  # fmt: skip


def pyplot() -> Any:
    """matplotlib's pyplot on the Agg backend, or a clear error naming the command that installs it."""
    try:
        matplotlib = importlib.import_module("matplotlib")
    except ImportError:
        msg = f"lira plot needs matplotlib; install it with: {INSTALL}"
        raise UsageError(msg) from None
    matplotlib.use("Agg")
    return importlib.import_module("matplotlib.pyplot")


@dataclass
class _Label:
    x: float
    y: float
    words: list[str]
    color: str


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
    with plt.rc_context({"font.size": FONT, "axes.titlesize": FONT, "legend.fontsize": FONT - 1}):
        figure, axes = plt.subplots(1, 2, figsize=SIZE, dpi=DPI)
        placed = []
        for ax, (a, b), view in ((axes[0], (0, 1), "top"), (axes[1], (0, 2), "side")):
            placed.append((ax, _draw(ax, content, a, b, view)))
            ax.set_xlabel("x (m)")
            ax.set_ylabel("y (m)" if view == "top" else "z (m)")
            ax.set_title(f"{view} view ({content.base} frame)")
            ax.set_aspect("equal", adjustable="datalim")
            ax.grid(True, linewidth=0.3, color="0.85")
            ax.margins(0.12)
        handles, names = axes[0].get_legend_handles_labels()
        unique = dict(zip(names, handles, strict=True))
        figure.legend(unique.values(), unique.keys(), loc="lower center", ncol=3, frameon=False)
        figure.suptitle(title(content, task), fontsize=FONT + 1)
        rows = (len(unique) + 2) // 3
        bottom = 0.05 + 0.045 * rows + (0.04 if content.scene and content.demos else 0)
        if content.scene is not None and content.demos:
            figure.text(0.5, bottom - 0.03, "Demonstration paths are drawn as recorded: they end "
                        "where the objects stood in the demonstrations, not in this scene.",
                        ha="center", fontsize=FONT - 1.5, style="italic", color="0.3")  # fmt: skip
        figure.tight_layout(rect=(0, bottom, 1, 0.95))
        figure.canvas.draw()  # the final limits, so labels are placed where they end up
        for ax, labels in placed:
            _place(figure, ax, labels)
        figure.savefig(path, format=image_format, dpi=DPI)
        plt.close(figure)


def _add(labels: list[_Label], x: float, y: float, words: str, color: str, span: float) -> None:
    """A label at (x, y), merged into one already there."""
    for label in labels:
        if abs(label.x - x) < MERGE * span and abs(label.y - y) < MERGE * span:
            if words not in label.words:
                label.words.append(words)
            return
    labels.append(_Label(x, y, [words], color))


def _draw(ax: Any, content: ViewContent, a: int, b: int, view: str) -> list[_Label]:
    """Every mark of one view; the labels asked for."""
    every = [np.zeros(3)] + [p[:3, 3] for s in content.segments for p in s.frames.values()]
    every += [g.position for s in content.segments for g in s.goals]
    points = np.array(every)
    span = float(max(np.ptp(points[:, a]), np.ptp(points[:, b]), 0.1))
    labels: list[_Label] = []
    for d, demo in enumerate(content.demos):
        colour, style = DEMO_STYLES[d % len(DEMO_STYLES)]
        ee = demo.ee[:, :3, 3]
        ax.plot(ee[:, a], ee[:, b], color=colour, linestyle=style, linewidth=0.9,
                label=f"demonstration {d + 1}: gripper path")  # fmt: skip
        for _, kind, position in demo.events:
            ax.plot(position[a], position[b], marker="v" if kind == "grasp" else "^",
                    color=colour, markersize=4, linestyle="none")  # fmt: skip
            ax.plot([], [], marker="v" if kind == "grasp" else "^", color="0.2", markersize=4,
                    linestyle="none", label=f"{kind} (in its path's colour)")  # fmt: skip
    frames = content.segments[0].frames if content.segments else {}
    for name, pose in frames.items():
        ax.plot(pose[a, 3], pose[b, 3], marker="s", color="black", markersize=3.5,
                linestyle="none", label="frame (object or base)")  # fmt: skip
        _add(labels, pose[a, 3], pose[b, 3], name, "black", span)
    for k, segment in enumerate(content.segments):
        colour = SEGMENT_COLORS[k % len(SEGMENT_COLORS)]
        for goal in segment.goals:
            p, name = goal.position, "+".join(goal.frames)
            if goal.valid:
                ax.plot(p[a], p[b], marker="o", color=colour, markersize=4.5, linestyle="none",
                        gid=f"valid-{view}-s{segment.index}-c{goal.index}",
                        label=f"valid goal, segment {segment.index} ({segment.action})")  # fmt: skip
                _add(labels, p[a], p[b], f"s{segment.index} #{goal.rank} {name}", colour, span)
            else:
                ax.plot(p[a], p[b], marker="x", color="0.6", markersize=3.5, linestyle="none",
                        label="eliminated goal (label: why)")  # fmt: skip
                _add(labels, p[a], p[b], f"s{segment.index} {name} ({goal.reason or 'eliminated'})",
                     "0.45", span)  # fmt: skip
        _groups(ax, content, segment, colour, a, b)
    return labels


def _groups(ax: Any, content: ViewContent, segment: Any, colour: str, a: int, b: int) -> None:
    patches = importlib.import_module("matplotlib.patches")
    for group in segment.groups:
        solid = group.proposed
        ax.add_patch(
            patches.Circle(
                (group.position[a], group.position[b]), content.radius, fill=False,
                edgecolor=colour, linestyle="-" if solid else "--", linewidth=0.9,
            )
        )  # fmt: skip
        ax.plot([], [], color="0.2", linestyle="-" if solid else "--", linewidth=0.9,
                label="proposed group (radius D/2)" if solid else "other group (radius D/2)")  # fmt: skip
    if segment.executed is not None:
        p = segment.executed[0]
        ax.plot(p[a], p[b], marker="*", color=colour, markersize=8, markeredgecolor="black",
                markeredgewidth=0.4, linestyle="none", label="goal lira executes")  # fmt: skip


def _place(figure: Any, ax: Any, labels: list[_Label]) -> None:
    """Each label at the first offset where it overlaps no label or mark placed before, inside the axes."""
    transforms = importlib.import_module("matplotlib.transforms")
    renderer = figure.canvas.get_renderer()
    inside = ax.get_window_extent(renderer)
    taken: list[Any] = []
    for label in labels:  # the marks themselves, a few points wide
        x, y = ax.transData.transform((label.x, label.y))
        taken.append(transforms.Bbox.from_extents(x - 6, y - 6, x + 6, y + 6))
    marks = list(zip(labels, list(taken), strict=True))
    for label, own in sorted(marks, key=lambda m: (m[0].x, m[0].y)):
        words = "\n".join(
            label.words[:4] + ([f"+{len(label.words) - 4} more"] if len(label.words) > 4 else [])
        )
        best: tuple[int, tuple[float, float]] | None = None
        for dx, dy in OFFSETS:
            text = _annotate(ax, words, label, (dx, dy))
            box = text.get_window_extent(renderer)
            within = inside.contains(box.x0, box.y0) and inside.contains(box.x1, box.y1)
            hits = sum(1 for o in taken if o is not own and box.overlaps(o)) + (
                0 if within else 100
            )
            if hits <= 0:
                taken.append(box)
                break
            text.remove()
            if best is None or hits < best[0]:
                best = (hits, (dx, dy))
        else:
            assert best is not None
            taken.append(_annotate(ax, words, label, best[1]).get_window_extent(renderer))


def _annotate(ax: Any, words: str, label: _Label, offset: tuple[float, float]) -> Any:
    dx, dy = offset
    far = abs(dx) + abs(dy) > 24
    return ax.annotate(
        words, (label.x, label.y), xytext=offset, textcoords="offset points",
        fontsize=LABEL_FONT, color=label.color,
        ha="left" if dx > 0 else "right" if dx < 0 else "center", va="bottom" if dy >= 0 else "top",
        arrowprops={"arrowstyle": "-", "color": "0.6", "linewidth": 0.4} if far else None,
    )  # fmt: skip
