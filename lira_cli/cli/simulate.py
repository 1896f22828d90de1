"""``lira simulate``: the questions a task needs in random scenes, answered by a truthful teacher."""

from __future__ import annotations

import json
from typing import TYPE_CHECKING, Annotated

import typer

from ..errors import UsageError
from ..model.kinds import Feedback
from .options import (
    TASK_FILE,
    JsonOption,
    NoRulesOption,
    TaskArgument,
    check_numbers,
    given,
    grouping_option,
)
from .output import stdout_console
from .render import candidate_name, fmt

if TYPE_CHECKING:
    from rich.console import Console

    from ..study import Report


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


def simulate(
    task: TaskArgument = TASK_FILE,
    scenes: Annotated[int, typer.Option("--scenes", help="Number of random scenes.", min=1)] = 100,
    seed: Annotated[int, typer.Option("--seed", help="Random seed of the scenes.", min=0)] = 0,
    feedback: Annotated[
        Feedback | None,
        typer.Option(
            "--feedback",
            help="The one feedback mode to measure. Default: each mode in turn.",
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
        float | None,
        grouping_option("A group holds the goals within half this distance (m) of its goal.", None),
    ] = None,
    no_rules: NoRulesOption = False,
    as_json: JsonOption = False,
) -> None:
    """Measure the questions a task needs in random scenes, answered by a truthful teacher."""
    from typing import get_args

    from ..model import load_model
    from ..query import QuerySettings
    from ..study import simulate as run_simulation

    check_numbers(positive={"--grouping-distance": grouping_distance})
    model = load_model(task)
    report = run_simulation(
        model,
        str(task),
        scenes=scenes,
        seed=seed,
        modes=[feedback] if feedback else list(get_args(Feedback)),
        intended=_intended(intended),
        settings=QuerySettings(**given(grouping_distance=grouping_distance), rules=not no_rules),
        in_a_row=in_a_row,
    )
    if as_json:
        typer.echo(json.dumps(report.as_json(), indent=2))
        return
    render_simulation(stdout_console(), report)


def render_simulation(console: Console, report: Report) -> None:
    """Per feedback mode: questions against the floor, the safety columns, the baseline."""
    from rich.table import Table

    from ..study.simulate import WRONG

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
        f"goals > {100 * WRONG:g} cm off",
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
            fmt(ratio, 2),
            str(s["wrong_goals"]),
            str(s["true_frames_eliminated"]),
            f"{s['kinesthetic_mean']:.2f}",
        )
    console.print(table)
    failed = sum(m.summary()["failed"] for m in modes)
    if failed:
        console.print(f"[yellow]{failed} scene queries ended early (no candidate left)[/yellow]")
