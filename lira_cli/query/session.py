"""Disambiguation in a new scene (Algorithm 1 and C.3 of the paper) as a state machine.

A :class:`Session` walks the task's segments in a scene. For each it groups
the valid candidates' goals (:mod:`.grouping`) and either resolves the
segment (one group) or proposes the most likely group and waits for an
:class:`~lira_cli.model.Answer`, whose meaning :mod:`.feedback` decides.
Every answer eliminates candidates in the session's copy of the model
(reason ``feedback``) and is appended to its history; the scene moves on
with each resolved goal (:mod:`.world`). Where several ambiguous segments
share a relation, one rule question (:class:`~.events.AskRule`, see
:mod:`.rules`; a :class:`~.rulebook.RuleBook` keeps them) may ask about all
of them at once; a confirmed rule is a fact of the task and settles its
segments in later scenes too. The session prints nothing and reads nothing:
the text prompt and the JSON-lines protocol drive it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..errors import SceneError
from ..geometry.transforms import FloatArray
from ..model import (
    Answer,
    Plan,
    PlanSegment,
    TaskModel,
)
from ..model.files import path_text
from .events import Ask, AskRule, Done, Event, Invalid, Resolved
from .feedback import Keep, Refuse, Skip
from .groups import Group
from .question import Opening, Question, refusal
from .rulebook import RuleBook
from .scene import Scene, check_scene
from .settings import QuerySettings
from .table import working_copy
from .world import World


@dataclass
class Session:
    """One query of a task in a scene.

    Args:
        model: The task; the session works on a copy (:attr:`model`).
        scene: Frame poses of the scene, in the task's base frame.
        settings: Grouping and feedback.

    Attributes:
        notes: Warnings for the teacher (frames missing from the scene, a
            frame lost with a skipped grasp), added as they arise.
        remarks: Plain notes (scene frames the task does not know).
        world: The scene as it moves on (frame poses, carried frames).
        plan: The segments resolved (or skipped) so far.
        pending: The question of one segment waiting for an answer, if any.
        pending_rule: The rule question waiting for an answer, if any (then ``pending`` is
            None: a front end that knows no rule questions stops rather than answer one).
        unsent: Events of a call that then failed with a SceneError, for the front end to show.

    Raises:
        SceneError: The scene is in another base frame or names none of the task's frames.
    """

    model: TaskModel
    scene: Scene
    settings: QuerySettings = field(default_factory=QuerySettings)
    notes: list[str] = field(default_factory=list)
    remarks: list[str] = field(default_factory=list)
    questions: int = 0
    #: Live (a robot executes each segment): stop after each segment resolved here, until
    #: :meth:`proceed` gives the scene as the robot left it.
    live: bool = False

    def __post_init__(self) -> None:
        self.model = working_copy(self.model)
        poses, warnings, remarks = check_scene(self.scene, self.model)
        self.notes.extend(warnings)
        self.remarks.extend(remarks)
        # The world's notes are the session's: a skipped grasp is said as it happens.
        self.world = World(poses, notes=self.notes)
        self.plan: list[PlanSegment] = []
        self.pending: Ask | None = None
        self.pending_rule: AskRule | None = None
        self.unsent: list[Event] = []
        self._rules = RuleBook.of(self.model, self.scene.source, self.settings)
        self._index = 0
        self._question: Question | None = None
        self._previous: set[str] = set()
        # A query of this scene that stopped early resumes after what it handled.
        self._replay = self.model.stopped(self.scene.source)
        self._open = Opening.of(self.model, self.scene.source, self.settings, poses)
        #: Live: a segment was resolved and the robot executes it before the next one opens.
        self.paused = False
        self._replayed = False
        #: Per segment resolved, the free frames' poses it was resolved in.
        self.scene_at: list[dict[str, FloatArray]] = []

    @property
    def finished(self) -> bool:
        """True when every segment has been handled."""
        return self._index >= len(self.model.segments)

    @property
    def groups(self) -> list[Group]:
        """The groups of the current segment (for drawing a map)."""
        return list(self._question.groups) if self._question else []

    @property
    def proposed(self) -> Group | None:
        """The group proposed in the pending question."""
        q = self._question
        asking = self.pending is not None or self.pending_rule is not None
        return q.groups[q.proposed] if q and q.proposed is not None and asking else None

    def plan_document(self, task: str) -> Plan:
        """The plan so far."""
        return Plan(
            task=path_text(task),
            scene=self.scene.source,
            base_frame=self.model.base_frame,
            segments=self.plan,
        )

    @property
    def resumed(self) -> int:
        """Segments taken over from a query of this scene that stopped early."""
        return len(self.model.stopped(self.scene.source))

    def start(self) -> list[Event]:
        """Events up to the first question (or to the end, when nothing is ambiguous)."""
        return self._run([])

    @property
    def executed(self) -> list[PlanSegment]:
        """The segments handled: live, the one resolved last only once the robot executed it."""
        return list(self.plan[:-1] if self.live and self.paused else self.plan)

    def saved_model(self) -> TaskModel:
        """The task to write: the answers so far, and where to resume if the query stopped early."""
        return self.model.stopping(self.scene.source, self.executed)

    def answer(self, answer: Answer) -> list[Event]:
        """Apply the teacher's answer to the pending question; events up to the next question.

        The feedback mode says which answers are offered; which it accepts is
        :meth:`~lira_cli.model.answers.Vocabulary.accepts` (every kind, today).
        """
        q = self._question
        unusable = refusal(self.pending_rule or self.pending, q, self.settings.feedback, answer)
        if unusable:
            return unusable
        if self.pending_rule is not None:
            return self._answer_rule(self.pending_rule, answer)
        assert self.pending is not None
        assert q is not None
        decision, entry = q.answered(answer, self.scene.source)
        if entry is None:  # refused: the same question stands
            assert isinstance(decision, Refuse)
            return [Invalid(decision.message), self.pending]
        if self.live:  # the robot was sent the proposed goal before the answer
            entry = entry.model_copy(update={"sent": self.pending.goal})
        self.model.history.append(entry)
        self.pending = None
        if isinstance(decision, Skip):
            return self._run(self._settle(q.plan_segment(None)))
        if isinstance(decision, Keep):
            return self._run(self._settle(q.plan_segment(q.resolution)))
        return self._run([])

    def pass_over(self) -> Ask | None:
        """Live: leave the pending question's group unasked (the robot may not go to its
        goal) and propose the next one; None when every group left was passed over."""
        assert self.pending is not None
        assert self._question is not None
        self.pending = self._question.pass_over(self.settings.feedback)
        return self.pending

    def proceed(self, poses: dict[str, FloatArray] | None) -> list[Event]:
        """Live: the poses of the frames as the robot left them (None: as the session
        moved them); events up to the next question."""
        self.paused = False
        if poses:
            self.world.observe(poses)
        return self._run([])

    def _run(self, events: list[Event]) -> list[Event]:
        """Resolve what needs no question; stop at the next one (events so far first)."""
        while not self.finished:
            if self._replay and self._question is None:
                # Settled as the stopped query of this scene did, and executed before it stopped.
                events += self._settle(self._replay.pop(0))
                self._replayed = True
                continue
            if self._pause_for_robot(events):  # executed before the next segment opens
                return events
            self._replayed = False
            q = self._question
            if q is None:
                try:
                    q = self._question = self._open(self._index, self.world, self._previous)
                except SceneError:
                    # What happened before the dead end is still news for the front end.
                    self.unsent = events
                    raise
            if q.settled:
                events += self._settle(q.plan_segment(q.resolution))
                continue
            if not q.groups:
                self.unsent = events
                msg = (
                    f"{self.scene.source}: segment {q.segment.index}: every candidate goal was "
                    "rejected in this scene; demonstrate the task in it (lira learn --into)"
                )
                raise SceneError(msg)
            stored = self._rules.stored(q)
            if stored is not None:
                self._rules.through(q, *stored)
                events += self._settle(q.plan_segment(q.resolution), stored[0])
                continue
            self.questions += 1
            rule = self._rules.propose(q, self._index, self.world, self._previous, self._open)
            if rule is not None:
                self.pending_rule = rule
                events.append(rule)
                return events
            self.pending = q.ask(self.settings.feedback)
            events.append(self.pending)
            return events
        if self._pause_for_robot(events):  # the last segment, executed before the query is done
            return events
        events.append(Done(self.questions))
        return events

    def _pause_for_robot(self, events: list[Event]) -> bool:
        """Live: the last event resolved a segment the robot has yet to execute (not one
        replayed from a stopped query); pause until :meth:`proceed`."""
        pause = self.live and bool(events) and isinstance(events[-1], Resolved)
        if pause and not self._replayed:
            self.paused = True
            return True
        return False

    def _settle(self, entry: PlanSegment, rule: int | None = None) -> list[Event]:
        """Record the current segment's plan entry, move the scene on, go to the next segment."""
        segment = self.model.segments[self._index]
        self.plan.append(entry)
        self.scene_at.append({f: p.copy() for f, p in self.world.free_poses().items()})
        self._index += 1
        following = self.model.segments[self._index] if not self.finished else None
        moved = self.world.advance(segment, following, entry.goal)
        # The temporal prior: the next segment tends to use this segment's frame or the one moved.
        self._previous = {*(entry.frames[0] if entry.frames else ()), *moved}
        self._question = None
        self.pending = None
        return [Resolved(segment.index, entry.frames or None, entry.goal, entry.asked, rule)]

    def _answer_rule(self, rule: AskRule, answer: Answer) -> list[Event]:
        """Yes settles every segment of the rule, no none; any other answer is the first
        segment's, as it would be to that question alone."""
        proposal, q = self._rules.take(), self._question
        assert q is not None
        self.pending_rule = None
        if answer.kind == "yes":
            self._rules.confirm(proposal, rule)
            return self._run([])
        self._rules.refuse(proposal, rule, answer.kind)
        if answer.kind == "no":
            q.proposed = None
            self.questions += 1
            self.pending = q.ask(self.settings.feedback)
            return [self.pending]
        at = len(self.model.history)
        self.pending = rule.first
        events = self.answer(answer)
        if events and isinstance(events[0], Invalid) and self.pending is rule.first:
            self.pending, self.pending_rule, self._rules.proposal = None, rule, proposal
            return [events[0], rule]
        self._rules.judge_first(proposal, rule, q, at)
        return events

    @property
    def rule_poses(self) -> list[dict[str, FloatArray]]:
        """Per segment of the pending rule, the free frames' poses when it is executed."""
        return self._rules.poses
