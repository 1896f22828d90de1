"""``lira history``: the teacher's answers, and taking one back."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from ..errors import plural
from .options import TASK_FILE, JsonOption, TaskArgument
from .output import note_line, stdout_console
from .render import history_table

if TYPE_CHECKING:
    from ..model import TaskModel


def history(
    task: TaskArgument = TASK_FILE,
    undo: Annotated[
        int | None,
        typer.Option(
            "--undo",
            help="Take back answer N (as numbered here) and everything it eliminated; writes TASK.",
            show_default=False,
        ),
    ] = None,
    as_json: JsonOption = False,
) -> None:
    """List the teacher's answers; take one back with --undo N."""
    from ..model import load_model
    from ..model.files import locked

    if undo is not None:
        with locked(task, doing="changed", fix="finish that one first (a query of it?)"):
            model = _take_back(task, undo)
    else:
        model = load_model(task)
    if as_json:
        numbered = [{"number": n, **h.model_dump()} for n, h in enumerate(model.history, start=1)]
        typer.echo(json.dumps({"task": str(task), "history": numbered}, indent=2))
        return
    console = stdout_console()
    if model.history:
        console.print(history_table(model))
    else:
        console.print(f"{task}: no answers yet")
    for stopped in model.progress:  # queries that stopped early: the same command resumes
        done = stopped.segments[-1].index if stopped.segments else 0
        console.print(
            f"stopped query of {stopped.scene}: {plural(len(stopped.segments), 'segment')} handled; "
            f"the same query resumes after segment {done}",
            markup=False,
        )


def _take_back(task: Path, undo: int) -> TaskModel:
    """Take back answer ``undo`` of the task file and write it; the task as it is now."""
    from ..learn.history import taken_back
    from ..learn.history import undo as undo_answer
    from ..model import load_model, save_model

    model = load_model(task)
    updated = undo_answer(model, undo)  # refuses an answer that does not exist
    save_model(updated, task)
    entry = model.history[undo - 1]
    taken = sorted(taken_back(model, undo))
    freed = sum(len(model.history[i - 1].eliminated) for i in taken)
    what = f"{entry.answer.kind} in segment {entry.segment}, {entry.scene}"
    if len(taken) > 1:
        what = f"a rule in {entry.scene}: answers {', '.join(map(str, taken))}"
    note_line(
        f"took back answer {undo} ({what}): {plural(freed, 'candidate')} valid again; wrote {task}"
    )
    return updated
