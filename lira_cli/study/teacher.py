"""A truthful teacher: it knows the frame it meant in each segment and answers accordingly."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..geometry.transforms import FloatArray
from ..model import Answer, Feedback, TaskModel
from ..model.answers import ANSWERS
from ..query import Ask, AskRule, Session, project_goals


def meant_goal(
    model: TaskModel, segment: int, frames: list[str], frame2base: Mapping[str, FloatArray]
) -> FloatArray | None:
    """Where the candidate on ``frames`` puts segment ``segment``'s goal (1-based) given these
    frame poses; None when the task has no such candidate or it cannot be placed."""
    candidates = [c for c in model.segments[segment - 1].candidates if c.frames == frames]
    if not candidates:
        return None
    positions, _, available = project_goals(candidates, dict(frame2base), model.base_frame)
    return positions[0] if available[0] else None


@dataclass(frozen=True)
class TruthfulTeacher:
    """Answers every question as a teacher who meant ``intended``.

    Attributes:
        intended: Segment index to the frames of the candidate meant.
        feedback: How it answers: yes, or the mode's correction (no, a push towards the goal
            meant, or a move to it; see :data:`~lira_cli.model.answers.ANSWERS`).
        tolerance: A goal executed within this distance (m) of the one meant is right.
    """

    intended: Mapping[int, list[str]]
    feedback: Feedback
    tolerance: float

    def goal(self, session: Session, segment: int) -> FloatArray | None:
        """Where the candidate meant puts the segment's goal in the session's scene now."""
        return meant_goal(
            session.model, segment, self.intended[segment], session.world.free_poses()
        )

    def answer(self, session: Session, ask: Ask) -> Answer:
        """The truthful answer to ``ask``."""
        meant = self.goal(session, ask.segment)
        executed = np.array(ask.goal.position)
        if meant is None:
            return Answer(kind="skip")
        if float(np.linalg.norm(meant - executed)) <= self.tolerance:
            return Answer(kind="yes")
        correction = ANSWERS.correction(self.feedback)
        if correction == "push":
            direction = meant - executed
            return Answer(
                kind="push",
                direction=(float(direction[0]), float(direction[1]), float(direction[2])),
            )
        if correction == "move":
            return Answer(kind="move", position=(float(meant[0]), float(meant[1]), float(meant[2])))
        return Answer(kind=correction)

    def answer_rule(self, session: Session, rule: AskRule) -> Answer:
        """Yes exactly when every goal the rule names is the one meant (each where its segment
        will be executed); else the correction of the first segment when its goal is wrong
        (a push or a move answers it), or no."""
        poses = session.rule_poses
        right = []
        for segment, goal, frames in zip(rule.segments, rule.goals, poses, strict=True):
            meant = meant_goal(session.model, segment, self.intended[segment], frames)
            gap = np.inf if meant is None else np.linalg.norm(meant - np.array(goal.position))
            right.append(bool(gap <= self.tolerance))
        if all(right):
            return Answer(kind="yes")
        if right[0]:
            return Answer(kind="no")
        return self.answer(session, rule.first)
