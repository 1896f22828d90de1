"""A truthful scripted teacher of the sample tasks: it knows which candidate is right and answers accordingly."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from lira_cli.demo.roles import RoleSpec
from lira_cli.geometry.transforms import FloatArray
from lira_cli.model import Answer, Feedback, load_model
from lira_cli.query import Ask, AskRule, QuerySettings, Session, load_scene, project_goals
from lira_cli.sim.tasks import TASKS
from tests.support import SAMPLES, triple


def truth(name: str) -> dict[int, list[str]]:
    """The right candidate of each segment of a sample task, by segment index (1-based)."""
    return dict(enumerate(TASKS[name].answer, start=1))


def scene_file(name: str, scene: str) -> Path:
    """A JSON scene of a sample task."""
    return SAMPLES / name / "scenes" / f"{scene}.json"


def sample_session(task: Path, name: str, scene: str, mode: Feedback = "label") -> Session:
    """A session on a learned sample task in one of its JSON scenes."""
    return Session(
        load_model(task),
        load_scene(scene_file(name, scene), RoleSpec()),
        QuerySettings(feedback=mode),
    )


def broken_stack(learned: Mapping[str, Path], mode: Feedback = "label") -> Session:
    """The box-stacking task where the stack is broken, asking about segment 2."""
    s = sample_session(learned["boxes"], "boxes", "stack_broken", mode)
    events = s.start()
    assert isinstance(events[-1], Ask)
    return s


def assert_truthful_plan(s: Session, name: str) -> None:
    """A truthful teacher never lets a wrong goal be resolved."""
    for step in s.plan:
        assert step.status == "resolved"
        assert truth(name)[step.index] in step.frames, (step.index, step.frames)


def standing(session: Session) -> Ask | None:
    """The segment question that stands: the one pending, or a rule question's first."""
    return session.pending or (session.pending_rule.first if session.pending_rule else None)


def true_goal(session: Session, truth: list[str]) -> FloatArray:
    """Where the right candidate puts the current segment's goal in this scene."""
    asked = standing(session)
    segment = session.model.segments[asked.segment - 1] if asked else None
    assert segment is not None
    candidate = next(c for c in segment.candidates if c.frames == truth)
    positions, _, available = project_goals(
        [candidate], session.world.poses, session.model.base_frame
    )
    assert available[0], f"the true candidate {truth} is not available in this scene"
    return np.asarray(positions[0], dtype=np.float64)


def answer(session: Session, ask: Ask, truth: Mapping[int, list[str]], mode: Feedback) -> Answer:
    """The truthful answer to ``ask`` in ``mode`` (label, push or move)."""
    right = truth[ask.segment]
    if right in ask.group:
        return Answer(kind="yes")
    if mode == "label":
        return Answer(kind="no")
    goal = true_goal(session, right)
    if mode == "push":
        return Answer(kind="push", direction=triple(goal - np.array(ask.goal.position)))
    return Answer(kind="move", position=triple(goal))


def rule_answer(
    session: Session, rule: AskRule, truth: Mapping[int, list[str]], mode: Feedback
) -> Answer:
    """The truthful answer to a rule question: yes when every group it names holds the right
    candidate; else the first segment's correction when that one is wrong, or no."""
    right = [truth[k] in group for k, group in zip(rule.segments, rule.groups, strict=True)]
    if all(right):
        return Answer(kind="yes")
    return Answer(kind="no") if right[0] else answer(session, rule.first, truth, mode)


def truthful(session: Session, truth: Mapping[int, list[str]], mode: Feedback) -> Answer:
    """The truthful answer to the question that stands (a rule question, or a segment's)."""
    if session.pending_rule is not None:
        return rule_answer(session, session.pending_rule, truth, mode)
    assert session.pending is not None
    return answer(session, session.pending, truth, mode)


def run(session: Session, truth: Mapping[int, list[str]], mode: Feedback) -> int:
    """Answer every question (rule questions too) truthfully; return the number asked."""
    session.start()
    while standing(session) is not None:
        session.answer(truthful(session, truth, mode))
    return session.questions
