"""The teacher's answers, and taking one back exactly.

Every candidate stays in the model, and each answer records what it
eliminated and what it made valid again, so undoing an answer is exact: the
candidates' states are rebuilt from the demonstrations and every other
answer is applied again in order.
"""

from __future__ import annotations

from ..errors import UsageError
from ..model import TaskModel
from .pipeline import build_segments


def undo(model: TaskModel, number: int) -> TaskModel:
    """The task without answer ``number`` (1-based) and what it eliminated or restored.

    An answer to a rule question, or one given through a rule, takes back the
    whole rule (see :func:`taken_back`). A query of an undone answer's scene that
    stopped early is forgotten: what it resolved may have depended on the answer.

    Raises:
        UsageError: There is no answer ``number``.
    """
    if not 1 <= number <= len(model.history):
        have = f"answers 1 to {len(model.history)}" if model.history else "no answers"
        msg = f"`undo` {number}: the task has {have}; see 'lira history'"
        raise UsageError(msg)
    taken = taken_back(model, number)
    history = [h for i, h in enumerate(model.history, start=1) if i not in taken]
    segments = build_segments(
        model.demonstrations, model.frames, model.base_frame, model.parameters
    )
    for entry in history:
        candidates = {tuple(c.frames): c for c in segments[entry.segment - 1].candidates}
        for frames in entry.eliminated:
            c = candidates.get(tuple(frames))
            if c is not None:
                c.status, c.reason = "eliminated", "feedback"
        for frames in entry.restored:
            c = candidates.get(tuple(frames))
            if c is not None and c.reason == "variance":
                c.status, c.reason = "valid", None
    scenes = {model.history[i - 1].scene for i in taken}
    progress = [p for p in model.progress if p.scene not in scenes]
    return model.model_copy(update={"segments": segments, "history": history, "progress": progress})


def taken_back(model: TaskModel, number: int) -> set[int]:
    """The answers (1-based) that undoing answer ``number`` takes back: itself and, for an
    answer to a rule question or one given through a rule, the rule's record and every
    yes given through it (a rule is one answer, taken back whole)."""
    entry = model.history[number - 1]
    rule = entry.rule.id if entry.rule is not None else entry.by_rule
    if rule is None:
        return {number}
    return {number} | {
        i
        for i, h in enumerate(model.history, start=1)
        if h.by_rule == rule or (h.rule is not None and h.rule.id == rule)
    }
