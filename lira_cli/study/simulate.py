"""``lira simulate``: queries in random scenes answered by a truthful teacher, summed up.

Each scene is queried with the task as learned; with ``in_a_row`` the scenes
are queried one after the other, so what the teacher taught in one scene is
known in the next, as with a real teacher. Per feedback mode, each scene
gives:

- ``questions`` asked;
- ``floor``: segments that are really ambiguous, where some valid candidate
  puts the goal farther than half the grouping distance from the one meant; one
  question each is the least any method could ask;
- ``wrong``: segments whose executed goal is more than :data:`WRONG` from the
  goal meant;
- ``lost``: whether a candidate the teacher meant was eliminated;
- ``kinesthetic``: the paper's baseline, a learner without ambiguity
  awareness that picks a valid candidate at random and needs a new full
  demonstration whenever its pick is wrong (the expected number of them,
  with the task as learned).
"""

from __future__ import annotations

import statistics
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ..errors import LiraError, UsageError
from ..geometry.transforms import FloatArray
from ..model import Feedback, TaskModel
from ..query import Event, QuerySettings, Resolved, Session, project_goals
from ..query.grouping import likeliest_as_demonstrated
from .scenes import Generated, random_scenes
from .teacher import TruthfulTeacher, meant_goal

#: An executed goal farther than this (m) from the one meant is wrong.
WRONG = 0.02


@dataclass(frozen=True)
class SceneResult:
    """One scene of one mode."""

    kind: str
    questions: int
    floor: int
    wrong: int
    lost: bool
    kinesthetic: float
    failed: str | None = None


@dataclass
class ModeReport:
    """Every scene of one feedback mode."""

    feedback: Feedback
    scenes: list[SceneResult] = field(default_factory=list)

    def summary(self) -> dict[str, Any]:
        """Mean, median and max questions, the floor and the safety counts."""
        questions = [s.questions for s in self.scenes]
        return {
            "feedback": self.feedback,
            "scenes": len(self.scenes),
            "questions_mean": statistics.fmean(questions) if questions else 0.0,
            "questions_median": statistics.median(questions) if questions else 0.0,
            "questions_max": max(questions, default=0),
            "floor_mean": statistics.fmean(s.floor for s in self.scenes) if self.scenes else 0.0,
            "wrong_goals": sum(s.wrong for s in self.scenes),
            "true_frames_eliminated": sum(s.lost for s in self.scenes),
            "kinesthetic_mean": (
                statistics.fmean(s.kinesthetic for s in self.scenes) if self.scenes else 0.0
            ),
            "failed": sum(s.failed is not None for s in self.scenes),
        }


@dataclass
class Report:
    """What ``lira simulate`` found."""

    task: str
    seed: int
    intended: dict[int, list[str]]
    modes: list[ModeReport]

    def as_json(self) -> dict[str, Any]:
        """A plain-JSON form, for ``--json``."""
        return {
            "task": self.task,
            "seed": self.seed,
            "intended": {str(k): v for k, v in self.intended.items()},
            "modes": [m.summary() for m in self.modes],
            "scenes": {m.feedback: [vars(s) for s in m.scenes] for m in self.modes},
        }


def default_intended(model: TaskModel) -> dict[int, list[str]]:
    """Per segment, the valid candidate whose goal was nearest its frame's origin when demonstrated."""
    return {k: frames for k, (frames, _) in likeliest_as_demonstrated(model).items()}


def check_intended(model: TaskModel, intended: Mapping[int, list[str]]) -> None:
    """Every segment named must exist and have that candidate.

    Raises:
        UsageError: A segment or a candidate that the task does not have.
    """
    for index, frames in intended.items():
        if not 1 <= index <= len(model.segments):
            msg = f"`intended` {index}={'+'.join(frames)}: the task has segments 1 to {len(model.segments)}"
            raise UsageError(msg)
        names = ["+".join(c.frames) for c in model.segments[index - 1].candidates]
        if "+".join(frames) not in names:
            msg = (
                f"`intended` {index}={'+'.join(frames)}: segment {index} has no such candidate; "
                f"it has {', '.join(names)}"
            )
            raise UsageError(msg)


def _kinesthetic(learned: TaskModel, k: int, meant: Any, poses: Any) -> float:
    """Chance that a random pick among the learned task's valid candidates is wrong here."""
    valid = learned.segments[k].valid()
    positions, _, available = project_goals(valid, poses, learned.base_frame)
    if not available.any() or meant is None:
        return 0.0
    right = np.linalg.norm(positions[available] - meant, axis=1) <= WRONG
    return float(1.0 - right.mean())


def _run_scene(
    current: TaskModel,
    learned: TaskModel,
    scene: Any,
    kind: str,
    teacher: TruthfulTeacher,
    settings: QuerySettings,
) -> tuple[TaskModel, SceneResult]:
    session = Session(current, scene, settings)
    floor: set[int] = set()
    try:
        events = session.start()
        while True:
            _floor(session, teacher, events, floor, settings.group_radius)
            if session.pending_rule is not None:
                events = session.answer(teacher.answer_rule(session, session.pending_rule))
            elif session.pending is not None:
                events = session.answer(teacher.answer(session, session.pending))
            else:
                break
    except LiraError as err:
        return current, SceneResult(kind, session.questions, len(floor), 0, False, 0.0, err.message)
    wrong = 0
    kinesthetic = 0.0
    for k, entry in enumerate(session.plan):
        frames = teacher.intended.get(entry.index)
        if frames is None or entry.goal is None:
            continue
        meant = meant_goal(session.model, entry.index, frames, session.scene_at[k])
        if meant is not None and np.linalg.norm(np.array(entry.goal.position) - meant) > WRONG:
            wrong += 1
        kinesthetic += _kinesthetic(learned, k, meant, session.scene_at[k])
    lost = any(
        c.status == "eliminated"
        for index, frames in teacher.intended.items()
        for c in session.model.segments[index - 1].candidates
        if c.frames == frames
    )
    result = SceneResult(kind, session.questions, len(floor), wrong, lost, kinesthetic)
    return session.model, result


def _floor(
    session: Session,
    teacher: TruthfulTeacher,
    events: Sequence[Event],
    floor: set[int],
    radius: float,
) -> None:
    """Add to ``floor`` the segments really ambiguous among those in question: some valid
    candidate puts the goal farther than ``radius`` from the one meant. A segment is in
    question when it is asked, when a rule question covers it, or when a confirmed rule
    settles it (asking segment by segment would have asked it)."""
    found: dict[int, tuple[dict[str, FloatArray], list[list[str]]]] = {}
    if session.pending is not None:
        found[session.pending.segment] = (session.world.free_poses(), [])
    if session.pending_rule is not None:
        for segment, poses in zip(session.pending_rule.segments, session.rule_poses, strict=True):
            found[segment] = (poses, [])
    for event in events:
        if isinstance(event, Resolved) and event.rule is not None and not event.asked:
            # What the rule's yes eliminated was valid when the segment was in question.
            back = next(
                (
                    h.eliminated
                    for h in reversed(session.model.history)
                    if h.segment == event.segment and h.by_rule == event.rule
                ),
                [],
            )
            found[event.segment] = (session.scene_at[event.segment - 1], back)
    for segment, (frames, back) in found.items():
        meant = meant_goal(session.model, segment, teacher.intended[segment], frames)
        if segment in floor or meant is None:
            continue
        placed = [
            c
            for c in session.model.segments[segment - 1].candidates
            if c.status == "valid" or c.frames in back
        ]
        positions, _, available = project_goals(placed, dict(frames), session.model.base_frame)
        gaps = np.linalg.norm(positions[available] - meant, axis=1)
        if (gaps > radius).any():
            floor.add(segment)


def _usable_scenes(
    model: TaskModel, meant: Mapping[int, list[str]], count: int, seed: int
) -> list[Generated]:
    """``count`` scenes in which every candidate meant can place its goal (a pair's two
    frames made to coincide cannot)."""
    usable: list[Generated] = []
    for g in random_scenes(model, 20 * count + 20, seed):
        if len(usable) == count:
            break
        if all(
            meant_goal(model, index, frames, g.scene.frames) is not None
            for index, frames in meant.items()
        ):
            usable.append(g)
    return usable


def simulate(
    model: TaskModel,
    task: str,
    *,
    scenes: int,
    seed: int,
    modes: Sequence[Feedback],
    intended: Mapping[int, list[str]] | None = None,
    settings: QuerySettings | None = None,
    in_a_row: bool = False,
) -> Report:
    """Query ``scenes`` random scenes in a row per feedback mode with a truthful teacher.

    Raises:
        UsageError: ``intended`` names a segment or candidate the task does not have.
    """
    settings = settings or QuerySettings()
    meant = {**default_intended(model), **(intended or {})}
    check_intended(model, meant)
    generated = _usable_scenes(model, meant, scenes, seed)
    reports = []
    for mode in modes:
        mode_settings = replace(settings, feedback=mode)
        teacher = TruthfulTeacher(meant, mode, settings.group_radius)
        current = model
        report = ModeReport(mode)
        for g in generated:
            taught, result = _run_scene(current, model, g.scene, g.kind, teacher, mode_settings)
            report.scenes.append(result)
            if in_a_row:
                current = taught
        reports.append(report)
    return Report(task, seed, meant, reports)
