"""``lira history``: the teacher's answers, and taking one back."""

from __future__ import annotations

import json
from typing import Annotated

import typer

from .options import TASK_FILE, JsonOption, TaskArgument, plural
from .output import note_line, stdout_console
from .render import history_table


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
    from ..learn.history import undo as undo_answer
    from ..model import load_model, save_model

    model = load_model(task)
    if undo is not None:
        from ..learn.history import taken_back

        updated = undo_answer(model, undo)  # refuses an answer that does not exist
        save_model(updated, task)
        entry = model.history[undo - 1]
        taken = sorted(taken_back(model, undo))
        freed = sum(len(model.history[i - 1].eliminated) for i in taken)
        what = f"{entry.answer.kind} in segment {entry.segment}, {entry.scene}"
        if len(taken) > 1:
            what = f"a rule: answers {', '.join(map(str, taken))}, {entry.scene}"
        note_line(
            f"took back answer {undo} ({what}): "
            f"{plural(freed, 'candidate')} valid again; wrote {task}"
        )
        model = updated
    if as_json:
        numbered = [{"number": n, **h.model_dump()} for n, h in enumerate(model.history, start=1)]
        typer.echo(json.dumps({"task": str(task), "history": numbered}, indent=2))
        return
    console = stdout_console()
    if model.history:
        console.print(history_table(model))
    else:
        console.print(f"{task}: no answers yet")
