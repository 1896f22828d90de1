"""Disambiguation in a new scene (Algorithm 1 and C.3 of the paper) as a state machine.

A :class:`Session` walks the task's segments in a scene. For each it groups
the valid candidates' goals (:mod:`.grouping`) and either resolves the
segment (one group) or proposes the most likely group and waits for an
:class:`~lira_cli.model.Answer`, whose meaning :mod:`.feedback` decides.
Every answer eliminates candidates in the session's copy of the model
(reason ``feedback``) and is appended to its history; the scene moves on
with each resolved goal (:mod:`.world`). Where several ambiguous segments
share a relation, one rule question (:class:`~.events.AskRule`, see
:mod:`.rules`) may ask about all of them at once; a confirmed rule is a fact
of the task and settles its segments in later scenes too. The session prints
nothing and reads nothing: the text prompt and the JSON-lines protocol drive it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from datetime import datetime, timezone

import numpy as np

from ..errors import SceneError
from ..geometry.transforms import FloatArray
from ..model import (
    Answer,
    HistoryEntry,
    Plan,
    PlanSegment,
    Progress,
    TaskModel,
    transforms_from_poses,
)
from ..model.answers import ANSWERS
from ..model.files import path_text
from .events import Ask, AskRule, Done, Event, Invalid, Resolved
from .feedback import Keep, Refuse, Skip
from .groups import Group
from .placing import place_candidates
from .priors import static_frames
from .question import Question
from .relations import relations
from .rules import Proposal, next_rule_id, propose, rule_event, rule_record, stored_group
from .scene import Scene, check_scene
from .settings import QuerySettings
from .table import CandidateTable, working_copy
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
        #: Each segment's candidates as columns, read once (what answers change is not in them).
        self._tables = [CandidateTable.of(s.candidates) for s in self.model.segments]
        poses, warnings, remarks = check_scene(self.scene, self.model)
        self.notes.extend(warnings)
        self.remarks.extend(remarks)
        # The world's notes are the session's: a skipped grasp is said as it happens.
        self.world = World(poses, notes=self.notes)
        self.plan: list[PlanSegment] = []
        self.pending: Ask | None = None
        self.pending_rule: AskRule | None = None
        self.unsent: list[Event] = []
        self._proposal: Proposal | None = None
        self._relations = relations(self.model) if self.settings.rules else []
        #: Segments of rules refused (or answered for their first segment) in this scene.
        self._ruled_out: set[int] = set()
        #: Rules confirmed in this scene, and the goal each named per segment.
        self._named: dict[int, dict[int, FloatArray]] = {}
        self._index = 0
        self._question: Question | None = None
        self._previous: set[str] = set()
        # A query of this scene that stopped early resumes after what it handled.
        resumed = next((p for p in self.model.progress if p.scene == self.scene.source), None)
        self._replay: list[PlanSegment] = list(resumed.segments) if resumed else []
        # Frames where every demonstration started with them: they stay put.
        starts = [
            dict(
                zip(
                    d.segments[0].frame_poses,
                    transforms_from_poses(list(d.segments[0].frame_poses.values())),
                    strict=True,
                )
            )
            for d in self.model.demonstrations
            if d.segments and d.segments[0].frame_poses
        ]
        self._static = static_frames(poses, starts, self.model.base_frame)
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
        entry = next((p for p in self.model.progress if p.scene == self.scene.source), None)
        return len(entry.segments) if entry else 0

    def start(self) -> list[Event]:
        """Events up to the first question (or to the end, when nothing is ambiguous)."""
        return self._run([])

    @property
    def executed(self) -> list[PlanSegment]:
        """The segments handled: live, the one resolved last only once the robot executed it."""
        return list(self.plan[:-1] if self.live and self.paused else self.plan)

    def saved_model(self) -> TaskModel:
        """The task to write: the answers so far, and where to resume if the query stopped early."""
        progress = [p for p in self.model.progress if p.scene != self.scene.source]
        done = self.executed
        if done and len(done) < len(self.model.segments):
            progress.append(Progress(scene=self.scene.source, segments=done))
        return self.model.model_copy(update={"progress": progress})

    def answer(self, answer: Answer) -> list[Event]:
        """Apply the teacher's answer to the pending question; events up to the next question.

        The feedback mode says which answers are offered; which it accepts is
        :meth:`~lira_cli.model.answers.Vocabulary.accepts` (every kind, today).
        """
        q = self._question
        unusable = self._unusable(answer)
        if unusable:
            return unusable
        if self.pending_rule is not None:
            return self._answer_rule(self.pending_rule, answer)
        assert self.pending is not None
        assert q is not None
        assert q.proposed is not None
        proposed = q.groups[q.proposed].frames
        decision, eliminated = q.apply(answer)
        if isinstance(decision, Refuse):
            return [Invalid(decision.message), self.pending]
        entry = q.history_entry(
            self.scene.source, self.settings.feedback, proposed, answer, eliminated
        )
        if self.live:  # the robot was sent the proposed goal before the answer
            entry = entry.model_copy(update={"sent": self.pending.goal})
        self.model.history.append(entry)
        self.pending = None
        if isinstance(decision, Skip):
            return self._run(self._resolve(q, None))
        if isinstance(decision, Keep):
            return self._run(self._resolve(q, q.resolution))
        return self._run([])

    def pass_over(self) -> Ask | None:
        """Live: leave the pending question's group unasked (the robot may not go to its
        goal) and propose the next one; None when every group left was passed over."""
        assert self.pending is not None
        assert self._question is not None
        self.pending = self._question.pass_over(self.settings.feedback)
        return self.pending

    def _unusable(self, answer: Answer) -> list[Event]:
        """The events refusing an answer: no question stands, or the mode does not take it."""
        q = self._question
        standing = self.pending_rule or self.pending
        if standing is None or q is None or q.proposed is None:
            return [Invalid("there is no question to answer")]
        if not ANSWERS.accepts(self.settings.feedback, answer.kind):
            offered = ", ".join(ANSWERS.offered(self.settings.feedback))
            return [Invalid(f"--feedback {self.settings.feedback} takes {offered}"), standing]
        return []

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
                events += self._take_over(self._replay.pop(0))
                continue
            if self._pause_for_robot(events):  # executed before the next segment opens
                return events
            self._replayed = False
            q = self._question
            if q is None:
                try:
                    q = self._question = self._open()
                except SceneError:
                    # What happened before the dead end is still news for the front end.
                    self.unsent = events
                    raise
            if q.settled:
                events += self._resolve(q, q.resolution)
                continue
            if not q.groups:
                self.unsent = events
                msg = (
                    f"{self.scene.source}: segment {q.segment.index}: every candidate goal was "
                    "rejected in this scene; demonstrate the task in it (lira learn --into)"
                )
                raise SceneError(msg)
            stored = self._stored(q)
            if stored is not None:
                events += self._through_rule(q, *stored)
                continue
            self.questions += 1
            rule = self._propose(q)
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

    def _open(self) -> Question:
        return self._open_in(self._index, self.world, self._previous)

    def _open_in(self, index: int, world: World, previous: set[str]) -> Question:
        """Segment ``index`` (0-based) in ``world``, with the temporal prior's frames."""
        segment = self.model.segments[index]
        placed = place_candidates(
            segment,
            world.free_poses(),
            self.model.base_frame,
            self.scene.source,
            previous=previous,
            static=self._static,
            demonstrations=len(self.model.demonstrations),
            table=self._tables[index],
        )
        return Question(segment, placed, self.settings)

    def _resolve(self, q: Question, group: Group | None, rule: int | None = None) -> list[Event]:
        """Settle the question's segment on ``group`` (None: skipped), through ``rule`` if given."""
        return self._settle(q.plan_segment(group), rule)

    def _take_over(self, entry: PlanSegment) -> list[Event]:
        """Settle a segment as the stopped query of this scene did."""
        events = self._settle(entry)
        self._replayed = True  # executed before the query stopped: nothing for a robot to do
        return events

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

    # --- Rule questions (see :mod:`.rules`) ---------------------------------------

    def _propose(self, q: Question) -> AskRule | None:
        """A rule question from ``q``'s segment on, when one lowers the expected questions."""
        if not self._relations:
            return None
        proposal = propose(
            self.model,
            self._relations,
            q,
            self._index,
            self.world,
            self._previous,
            self._open_in,
            self.settings,
            excluded=self._ruled_out,
        )
        if proposal is None:
            return None
        q.proposed = q.groups.index(proposal.steps[0].group)
        self._proposal = proposal
        return rule_event(proposal, q.ask(self.settings.feedback), self.model.base_frame)

    @property
    def rule_poses(self) -> list[dict[str, FloatArray]]:
        """Per segment of the pending rule, the free frames' poses when it is executed."""
        return [s.poses for s in self._proposal.steps] if self._proposal else []

    def _stored(self, q: Question) -> tuple[int, int] | None:
        """``(rule id, group)`` when confirmed rules settle ``q``: one group, and for a rule
        confirmed in this scene the very goal it named."""
        found = stored_group(self.model.history, q)
        if found is None:
            return None
        named = self._named.get(found[0], {}).get(q.segment.index)
        if named is not None and np.linalg.norm(q.groups[found[1]].position - named) > 1e-6:
            return None
        return found

    def _through_rule(self, q: Question, rule_id: int, g: int) -> list[Event]:
        """Settle ``q`` on group ``g`` as a yes given through the confirmed rule ``rule_id``."""
        q.proposed = g
        proposed = q.groups[g].frames
        answer = Answer(kind="yes")
        _, eliminated = q.apply(answer)
        if rule_id in self._named:
            q.asked = True  # the teacher was asked, through the rule, in this scene
        entry = q.history_entry(
            self.scene.source, self.settings.feedback, proposed, answer, eliminated
        )
        self.model.history.append(entry.model_copy(update={"by_rule": rule_id}))
        return self._resolve(q, q.resolution, rule_id)

    def _record(self, proposal: Proposal, rule: AskRule, kind: str) -> HistoryEntry:
        """The history's record of the answer to a rule question (it eliminates nothing)."""
        first = rule.first
        return HistoryEntry(
            timestamp=datetime.now(timezone.utc).isoformat(timespec="seconds"),
            scene=self.scene.source,
            segment=first.segment,
            feedback=self.settings.feedback,
            proposed=first.group,
            answer=Answer(kind="yes" if kind == "yes" else "no"),
            eliminated=[],
            rule=rule_record(proposal, next_rule_id(self.model.history), self.model.base_frame),
        )

    def _answer_rule(self, rule: AskRule, answer: Answer) -> list[Event]:
        """Yes settles every segment of the rule, no none; any other answer is the first
        segment's, as it would be to that question alone."""
        proposal = self._proposal
        q = self._question
        assert proposal is not None
        assert q is not None
        self.pending_rule, self._proposal = None, None
        if answer.kind == "yes":
            record = self._record(proposal, rule, "yes")
            assert record.rule is not None
            self.model.history.append(record)
            self._named[record.rule.id] = {s.segment: s.group.position for s in proposal.steps}
            return self._run([])
        self._ruled_out.update(rule.segments)
        if answer.kind == "no":
            self.model.history.append(self._record(proposal, rule, "no"))
            q.proposed = None
            self.questions += 1
            self.pending = q.ask(self.settings.feedback)
            return [self.pending]
        at = len(self.model.history)
        self.pending = rule.first
        events = self.answer(answer)
        if events and isinstance(events[0], Invalid) and self.pending is rule.first:
            self.pending, self.pending_rule, self._proposal = None, rule, proposal
            return [events[0], rule]
        named = q.segment.candidates[proposal.steps[0].candidate]
        if named.status == "eliminated":  # the first goal named was wrong: so is the rule
            self.model.history.insert(at, self._record(proposal, rule, "no"))
        return events

    @property
    def poses(self) -> dict[str, FloatArray]:
        """``(4, 4)`` pose of every frame whose place in the scene is known."""
        return self.world.poses

    @property
    def carried(self) -> list[str]:
        """Frames in the gripper during the current segment."""
        return self.world.carried
