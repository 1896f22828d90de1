"""The figure of a task (``lira plot``): a top view and a side view, drawn with matplotlib.

matplotlib is an optional extra (``pip install "lira-cli[plot]"``). Every
valid candidate's goal is one marker in each view, with the SVG id
``valid-top-s<segment>-c<index>`` (``-side-`` in the side view), so a figure
can be checked or styled by id.
"""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import Any

from ..errors import UsageError
from .content import ViewContent

INSTALL = 'pip install "lira-cli[plot]"'
#: Inches, and dots per inch for PNG: 1200 x 560 pixels.
SIZE = (12.0, 5.6)
DPI = 100
SEGMENT_COLORS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#e377c2"]


def pyplot() -> Any:
    """matplotlib's pyplot on the Agg backend, or a clear error naming the command that installs it."""
    try:
        matplotlib = importlib.import_module("matplotlib")
    except ImportError:
        msg = f"lira plot needs matplotlib; install it with: {INSTALL}"
        raise UsageError(msg) from None
    matplotlib.use("Agg")
    return importlib.import_module("matplotlib.pyplot")


def plot(content: ViewContent, path: Path, image_format: str, title: str) -> None:
    """Draw the figure into ``path`` as ``svg`` or ``png``."""
    plt = pyplot()
    figure, axes = plt.subplots(1, 2, figsize=SIZE, dpi=DPI)
    for ax, (a, b), view in ((axes[0], (0, 1), "top"), (axes[1], (0, 2), "side")):
        _draw(ax, content, a, b, view)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)" if view == "top" else "z (m)")
        ax.set_title(f"{view} view, {content.base} frame")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, linewidth=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    unique = dict(zip(labels, handles, strict=True))
    figure.legend(
        unique.values(), unique.keys(), loc="lower center", ncol=min(len(unique), 6), fontsize=8
    )
    figure.suptitle(title)
    figure.tight_layout(rect=(0, 0.08, 1, 0.95))
    figure.savefig(path, format=image_format, dpi=DPI)
    plt.close(figure)


def _draw(ax: Any, content: ViewContent, a: int, b: int, view: str) -> None:
    for demo in content.demos:
        points = demo.ee[:, :3, 3]
        ax.plot(points[:, a], points[:, b], color="0.6", linewidth=0.8, label="demonstrated path")
        for _, kind, position in demo.events:
            ax.plot(position[a], position[b], marker="v" if kind == "grasp" else "^", color="0.3",
                    markersize=5, linestyle="none", label=kind)  # fmt: skip
    frames = content.segments[0].frames if content.segments else {}
    for name, pose in frames.items():
        ax.plot(pose[a, 3], pose[b, 3], marker="s", color="black",
                markersize=4, linestyle="none", label="frame")  # fmt: skip
        ax.annotate(
            name, (pose[a, 3], pose[b, 3]), fontsize=6, xytext=(3, 3), textcoords="offset points"
        )
    for k, segment in enumerate(content.segments):
        color = SEGMENT_COLORS[k % len(SEGMENT_COLORS)]
        for goal in segment.goals:
            p = goal.position
            if goal.valid:
                ax.plot(p[a], p[b], marker="o", color=color, markersize=6, linestyle="none",
                        gid=f"valid-{view}-s{segment.index}-c{goal.index}",
                        label=f"segment {segment.index} valid")  # fmt: skip
            else:
                ax.plot(p[a], p[b], marker="x", color="0.7", markersize=4, linestyle="none",
                        label="eliminated")  # fmt: skip
        for group in segment.groups:
            circle = _patches().Circle(
                (group.position[a], group.position[b]), content.radius, fill=False,
                edgecolor=color, linestyle="-" if group.proposed else "--", linewidth=1.0,
            )  # fmt: skip
            ax.add_patch(circle)
            ax.annotate(", ".join("+".join(f) for f in group.members), (group.position[a], group.position[b]),
                        fontsize=6, color=color, xytext=(0, 8), textcoords="offset points", ha="center")  # fmt: skip


def _patches() -> Any:
    return importlib.import_module("matplotlib.patches")
