"""Disambiguation in a new scene (Algorithm 1 and C.3 of the paper) as a state machine.

A :class:`Session` walks the task's segments in a scene. For each it groups
the valid candidates' goals (:mod:`.grouping`) and either resolves the
segment (one group) or proposes the most likely group and waits for an
:class:`~lira_cli.model.Answer`, whose meaning :mod:`.feedback` decides.
Every answer eliminates candidates in the session's copy of the model
(reason ``feedback``) and is appended to its history; the scene moves on
with each resolved goal (:mod:`.world`). The session prints nothing and
reads nothing: the text prompt and the JSON-lines protocol drive it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from datetime import datetime, timezone

from ..errors import SceneError
from ..geometry.transforms import FloatArray
from ..model import Answer, HistoryEntry, Plan, PlanSegment, Segment, TaskModel
from .events import Ask, Done, Event, Invalid, Resolved
from .feedback import Keep, Refuse, Reject, Skip, decide
from .grouping import Group, candidate_groups, proposal_order
from .scene import Scene, check_scene
from .settings import QuerySettings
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
        plan: The segments resolved (or skipped) so far.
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

    def __post_init__(self) -> None:
        self.model = self.model.model_copy(deep=True)
        poses, warnings, remarks = check_scene(self.scene, self.model)
        self.notes.extend(warnings)
        self.remarks.extend(remarks)
        # The world's notes are the session's: a skipped grasp is said as it happens.
        self.world = World(poses, notes=self.notes)
        self.plan: list[PlanSegment] = []
        self.unsent: list[Event] = []
        self._index = 0
        self._groups: list[Group] = []
        self._proposed: int | None = None
        self._asked = False
        self._pending: Ask | None = None

    # -- what front ends read -------------------------------------------------

    @property
    def finished(self) -> bool:
        """True when every segment has been handled."""
        return self._index >= len(self.model.segments)

    @property
    def pending(self) -> Ask | None:
        """The question waiting for an answer, if any."""
        return self._pending

    @property
    def groups(self) -> list[Group]:
        """The groups of the current segment (for drawing a map)."""
        return list(self._groups)

    @property
    def poses(self) -> dict[str, FloatArray]:
        """``(4, 4)`` pose of every frame whose place in the scene is known."""
        return self.world.poses

    @property
    def carried(self) -> list[str]:
        """Frames in the gripper during the current segment."""
        return self.world.carried

    @property
    def proposed(self) -> Group | None:
        """The group proposed in the pending question."""
        return (
            self._groups[self._proposed] if self._proposed is not None and self._pending else None
        )

    def plan_document(self, task: str) -> Plan:
        """The plan so far."""
        return Plan(
            task=task, scene=self.scene.source, base_frame=self.model.base_frame, segments=self.plan
        )

    # -- questions and answers ------------------------------------------------

    def start(self) -> list[Event]:
        """Events up to the first question (or to the end, when nothing is ambiguous)."""
        return self._run()

    def answer(self, answer: Answer) -> list[Event]:
        """Apply the teacher's answer to the pending question; events up to the next question."""
        if self._pending is None or self._proposed is None:
            return [Invalid("there is no question to answer")]
        decision = decide(answer, self._groups, self._proposed, self.settings)
        if isinstance(decision, Refuse):
            return [Invalid(decision.message), self._pending]
        if isinstance(decision, Skip):
            self._record(answer, [])
            return self._run(self._resolve(None))
        if isinstance(decision, Keep):
            others = set(range(len(self._groups))) - {decision.group}
            self._record(answer, self._eliminate(others))
            return self._run(self._resolve(self._groups[decision.group]))
        return self._reject(decision, answer)

    @property
    def _segment(self) -> Segment:
        return self.model.segments[self._index]

    def _run(self, events: list[Event] | None = None) -> list[Event]:
        """Resolve what needs no question; stop at the next one (events so far first)."""
        events = list(events or [])
        while not self.finished:
            if not self._groups:
                try:
                    self._groups = candidate_groups(
                        self._segment,
                        self.world.free_poses(),
                        self.model.base_frame,
                        self.settings,
                        self.scene.source,
                    )
                except SceneError:
                    # What happened before the dead end is still news for the front end.
                    self.unsent = events
                    raise
                self._asked = False
            if len(self._groups) == 1:
                events += self._resolve(self._groups[0])
                continue
            if self._proposed is None:
                self._proposed = proposal_order(self._groups)[0]
            events.append(self._ask())
            return events
        events.append(Done(self.questions))
        return events

    def _ask(self) -> Ask:
        assert self._proposed is not None
        group = self._groups[self._proposed]
        self.questions += 1
        self._asked = True
        self._pending = Ask(
            segment=self._segment.index,
            action=self._segment.action_at_end,
            goal=group.goal,
            group=group.frames,
            groups_left=len(self._groups),
            feedback=self.settings.feedback,
        )
        return self._pending

    def _reject(self, decision: Reject, answer: Answer) -> list[Event]:
        self._record(answer, self._eliminate(decision.groups))
        chosen = self._groups[decision.next_group] if decision.next_group is not None else None
        remaining = [g for i, g in enumerate(self._groups) if i not in decision.groups]
        self._groups = remaining
        self._pending = None
        if len(remaining) == 1:
            return self._run(self._resolve(remaining[0]))
        self._proposed = remaining.index(chosen) if chosen is not None else None
        return self._run()

    # -- what answers leave behind: eliminations, history, the plan ----------------

    def _eliminate(self, groups: set[int] | frozenset[int]) -> list[list[str]]:
        eliminated = []
        for g in sorted(groups):
            for m in self._groups[g].members:
                candidate = self._segment.candidates[m]
                candidate.status = "eliminated"
                candidate.reason = "feedback"
                eliminated.append(list(candidate.frames))
        return eliminated

    def _record(self, answer: Answer, eliminated: list[list[str]]) -> None:
        assert self._proposed is not None
        self.model.history.append(
            HistoryEntry(
                timestamp=datetime.now(timezone.utc).isoformat(timespec="seconds"),
                scene=self.scene.source,
                segment=self._segment.index,
                feedback=self.settings.feedback,
                proposed=self._groups[self._proposed].frames,
                answer=answer,
                eliminated=eliminated,
            )
        )

    def _resolve(self, group: Group | None) -> list[Event]:
        segment = self._segment
        asked = self._asked
        self.plan.append(
            PlanSegment(
                index=segment.index,
                action_at_end=segment.action_at_end,
                status="resolved" if group is not None else "unresolved",
                goal=group.goal if group is not None else None,
                frames=group.frames if group is not None else [],
                asked=asked,
            )
        )
        following = (
            self.model.segments[self._index + 1]
            if self._index + 1 < len(self.model.segments)
            else None
        )
        self.world.advance(segment, following, group.goal if group is not None else None)
        event = Resolved(
            segment.index, group.frames if group else None, group.goal if group else None, asked
        )
        self._index += 1
        self._groups = []
        self._proposed = None
        self._pending = None
        self._asked = False
        return [event]
