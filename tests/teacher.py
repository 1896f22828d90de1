"""A truthful scripted teacher: it knows which candidate is right and answers accordingly."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from lira_cli.model import Answer
from lira_cli.query import Ask, Session, project_goals


def true_goal(session: Session, truth: list[str]) -> np.ndarray:
    """Where the right candidate puts the current segment's goal in this scene."""
    segment = session.model.segments[session.pending.segment - 1] if session.pending else None
    assert segment is not None
    candidate = next(c for c in segment.candidates if c.frames == truth)
    positions, _, available = project_goals([candidate], session.poses, session.model.base_frame)
    assert available[0], f"the true candidate {truth} is not available in this scene"
    return positions[0]


def answer(session: Session, ask: Ask, truth: Mapping[int, list[str]], mode: str) -> Answer:
    """The truthful answer to ``ask`` in ``mode`` (label, push or move)."""
    right = truth[ask.segment]
    if right in ask.group:
        return Answer(kind="yes")
    if mode == "label":
        return Answer(kind="no")
    goal = true_goal(session, right)
    if mode == "push":
        direction = goal - np.array(ask.goal.position)
        return Answer(kind="push", direction=tuple(float(v) for v in direction))
    return Answer(kind="move", position=tuple(float(v) for v in goal))


def run(session: Session, truth: Mapping[int, list[str]], mode: str) -> int:
    """Answer every question truthfully; return the number of questions asked."""
    session.start()
    while session.pending is not None:
        ask = session.pending
        session.answer(answer(session, ask, truth, mode))
    return session.questions
