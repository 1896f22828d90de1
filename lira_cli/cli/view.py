"""``lira view`` and ``lira plot``: a task (and a scene's groups) for Foxglove, or as a figure."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from ..errors import UsageError, plural
from .options import (
    STDOUT,
    TASK_FILE,
    VIEW,
    TaskArgument,
    check_numbers,
    check_output,
    given,
    grouping_option,
    role_spec,
)
from .output import note_line, warning_line

if TYPE_CHECKING:
    from ..view.content import ViewContent

GroupingOption = Annotated[
    float | None,
    grouping_option("Grouping distance (m) of the scene's groups, as in lira query.", VIEW),
]


def _content(
    task: Path, output: Path, scene: Path | None, grouping_distance: float | None, demos: bool
) -> ViewContent:
    """What a view or a figure draws, once the flags are checked."""
    from ..model import load_model
    from ..query import QuerySettings, load_scene
    from ..view.content import view_content

    check_numbers(positive={"--grouping-distance": grouping_distance}, non_negative={})
    check_output(output, "-o", [task, *([scene] if scene else [])])
    model = load_model(task)
    the_scene = None
    if scene is not None:
        the_scene = load_scene(scene, role_spec(), None, model.parameters.max_gap)
        for note in the_scene.notes:
            warning_line(note)
    # Each segment's groups as a query first meets them: no rule question settles them unseen.
    settings = QuerySettings(**given(grouping_distance=grouping_distance), rules=False)
    return view_content(model, the_scene, settings, demos=demos, warn=warning_line)


def view(
    task: TaskArgument = TASK_FILE,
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
    grouping_distance: GroupingOption = None,
) -> None:
    """Write what a task learned (and a scene's groups) as an MCAP file for Foxglove, and its layout."""
    from ..model.files import replace_together
    from ..view.foxglove import scene_points, sdk, view_topics, write_view
    from ..view.layout import layout, layout_path, write_layout

    sdk()
    content = _content(task, output, scene, grouping_distance, demos)
    outputs: list[tuple[Path, Callable[[Path], None]]] = [
        (output, lambda tmp: write_view(content, tmp))
    ]
    beside = layout_path(output)
    if output != STDOUT:  # a layout beside a file
        check_output(beside, "the layout beside -o", [task, *([scene] if scene else [])])
        settings = layout(view_topics(), content.base, scene_points(content))
        outputs.append((beside, lambda tmp: write_layout(settings, tmp)))
    replace_together(outputs)
    note_line(
        f"wrote {output}: {plural(len(content.segments), 'segment')}"
        + (f", {len(content.demos)} demonstrations" if content.demos else "")
        + (f", scene {content.scene}" if content.scene else "")
        + f"; open it in Lichtblick or Foxglove with the layout {beside} for every topic shown"
        " (Lichtblick: View, Import layout from file; Foxglove: Layouts, Import from file)"
    )


def plot(
    task: TaskArgument = TASK_FILE,
    output: Annotated[
        Path, typer.Option("--output", "-o", help="Figure to write: .svg or .png.")
    ] = Path("figure.svg"),
    scene: Annotated[
        Path | None,
        typer.Option("--scene", help="Also draw this scene's groups.", show_default=False),
    ] = None,
    grouping_distance: GroupingOption = None,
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
    content = _content(task, output, scene, grouping_distance, demos=True)
    replace_atomically(output, lambda tmp: draw(content, tmp, image_format, task.stem))
    valid = sum(1 for s in content.segments for g in s.goals if g.valid)
    note_line(
        f"wrote {output}: {plural(len(content.segments), 'segment')}, "
        f"{plural(valid, 'valid candidate goal')}"
    )
