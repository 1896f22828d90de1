"""The open question of one segment: the candidates still in question, their groups, the
one proposed, and what answers remove."""

from __future__ import annotations

from dataclasses import dataclass, field
from datetime import datetime, timezone

import numpy as np

from ..geometry.transforms import FloatArray
from ..model import Answer, Feedback, HistoryEntry, PlanSegment, Segment, TaskModel
from ..model.answers import ANSWERS
from .events import Ask, AskRule, Event, Invalid
from .feedback import Decision, Keep, Refuse, Reject, Situation, decide
from .grouping import candidate_groups, proposal_order
from .groups import Group
from .placing import Placed, place_candidates
from .priors import starting_poses, static_frames
from .settings import QuerySettings
from .table import CandidateTable
from .world import World


def _name(frames: list[str]) -> str:
    return "+".join(frames)


@dataclass
class Question:
    """One segment while its candidates are in question.

    Attributes:
        segment: The segment (of the session's copy of the task).
        placed: Its candidates placed in the scene.
        settings: Grouping and feedback.
        live: Indices of the candidates still in question.
        groups: Their groups.
        proposed: Index of the group proposed, None until a question is asked.
        asked: The teacher has been asked about this segment.
        kept: The group accepted by a "yes" (or a move), once there is one.
    """

    segment: Segment
    placed: Placed
    settings: QuerySettings
    live: set[int] = field(default_factory=set)
    groups: list[Group] = field(default_factory=list)
    proposed: int | None = None
    asked: bool = False
    kept: Group | None = None
    #: Candidates the last answer made valid again (the variance test had doubted them).
    restored: list[list[str]] = field(default_factory=list)
    #: Centres of the groups passed over unasked (a robot may not go to their goals).
    passed: set[int] = field(default_factory=set)
    _prefer: int | None = None
    _order: list[int] | None = None
    _weights: FloatArray | None = None
    _doubted: bool | None = None

    def __post_init__(self) -> None:
        if not self.live:
            self.live = set(self.placed.indices.tolist())
        self._regroup()

    @property
    def settled(self) -> bool:
        """The segment's goal needs no (more) question."""
        if self.kept is not None:
            return True
        # The last group is executed unasked, unless only the variance test's doubt keeps it.
        return len(self.groups) == 1 and not self.groups[0].doubtful

    @property
    def resolution(self) -> Group:
        """The group whose goal is executed once settled."""
        return self.kept if self.kept is not None else self.groups[0]

    @property
    def order(self) -> list[int]:
        """The groups from the most likely (:func:`~.grouping.proposal_order`), kept until
        the next regrouping."""
        if self._order is None:
            self._order = proposal_order(self.groups)
        return self._order

    @property
    def weights(self) -> FloatArray:
        """``(groups,)`` each group's prior weight, kept until the next regrouping."""
        if self._weights is None:
            self._weights = np.fromiter(
                (g.weight for g in self.groups), dtype=np.float64, count=len(self.groups)
            )
        return self._weights

    @property
    def any_doubtful(self) -> bool:
        """Some group is doubtful (only the variance test's doubt keeps it), until the next
        regrouping."""
        if self._doubted is None:
            self._doubted = any(g.doubtful for g in self.groups)
        return self._doubted

    def group_of(self, candidate: int) -> int | None:
        """The index of the group holding ``candidate`` (an index in the segment), if one does."""
        grouped, rows = self.placed.grouped, self.placed.rows([candidate])
        if grouped is None or len(rows) == 0:
            return None
        label = int(grouped.labels[rows[0]])
        return label if label >= 0 else None

    def _regroup(self) -> None:
        # live only shrinks from every placed candidate: as many means all of them
        among = None if len(self.live) == len(self.placed.indices) else self.live
        self.groups = candidate_groups(self.segment, self.placed, self.settings, among)
        self._order, self._weights, self._doubted = None, None, None
        self.proposed = None if self._prefer is None else self.group_of(self._prefer)

    def ask(self, feedback: Feedback) -> Ask:
        """Propose a group (the one a push pointed at, else the most likely)."""
        first = not self.asked
        if self.proposed is None:
            self.proposed = self._left()[0]
        group = self.groups[self.proposed]
        self.asked = True
        frames = group.frames
        return Ask(
            segment=self.segment.index,
            action=self.segment.action_at_end,
            goal=group.goal,
            group=frames,
            groups_left=len(self.groups),
            feedback=feedback,
            reason=self._reason(group, first, frames),
        )

    def _left(self) -> list[int]:
        """The groups not passed over, from the most likely (all of them if every one was)."""
        left = [g for g in self.order if self.groups[g].members[0] not in self.passed]
        return left or self.order

    def pass_over(self, feedback: Feedback) -> Ask | None:
        """Propose the next group, leaving the proposed one unasked and in question; None
        when every group has been passed over."""
        assert self.proposed is not None
        self.passed.add(self.groups[self.proposed].members[0])
        if all(g.members[0] in self.passed for g in self.groups):
            return None
        self.proposed = None
        return self.ask(feedback)

    def _reason(self, group: Group, first: bool, frames: list[list[str]]) -> str:
        """Why this group is proposed (``frames``: its members'), for the prompt."""
        names = ", ".join(_name(f) for f in frames)
        if group.doubtful:
            return (
                f"the demonstrations ruled out {names} by their variance, but not beyond doubt; "
                "is it right?"
            )
        if all(g.doubtful for g in self.groups if g is not group):
            return f"the demonstrations prefer {names}; confirm"
        if self._prefer is not None and self._prefer in group.members:
            return "the candidate goal most in the direction pushed"
        where = "proposed first" if first else "the most likely left"
        centre = group.centre_frames
        origin = (
            f"the line between {centre[0]} and {centre[1]}"
            if len(centre) == 2
            else f"{centre[0]}'s origin"
        )
        return f"{where}: its goal is {100.0 * group.origin_distance:.0f} cm from {origin}"

    def _situation(self) -> Situation:
        assert self.proposed is not None
        rows = self.placed.rows(self.live)
        return Situation(
            self.groups,
            self.proposed,
            self.placed.indices[rows].tolist(),
            self.placed.positions[rows],
            self.settings,
        )

    def apply(self, answer: Answer) -> tuple[Decision, list[list[str]]]:
        """Decide what ``answer`` means and eliminate accordingly.

        Returns:
            ``(decision, eliminated)``: the decision and the frames of every
            candidate it eliminated.
        """
        decision = decide(answer, self._situation())
        if isinstance(decision, Keep):
            return decision, self._keep(decision.candidate)
        if isinstance(decision, Reject):
            eliminated = self._eliminate(decision.candidates)
            self.live -= set(decision.candidates)
            self._prefer = decision.next_candidate
            self._regroup()
            return decision, eliminated
        return decision, []

    def _keep(self, candidate: int) -> list[list[str]]:
        """Execute ``candidate``'s goal: eliminate every goal farther than D from it."""
        rows = self.placed.rows(self.live)
        row = int(self.placed.rows([candidate])[0])
        gaps = np.linalg.norm(self.placed.positions[rows] - self.placed.positions[row], axis=1)
        indices = [int(i) for i in self.placed.indices[rows]]
        near = [
            i
            for i, gap in zip(indices, gaps, strict=True)
            if gap <= self.settings.grouping_distance
        ]
        close = set(near)
        far = [i for i in indices if i not in close]
        # What the teacher accepted is right here even if the variance test doubted it.
        doubted = [i for i in near if self.segment.candidates[i].reason == "variance"]
        self.placed.table.set_reason(self.segment.candidates, doubted, None)
        self.restored.extend(list(self.segment.candidates[i].frames) for i in doubted)
        members = [candidate, *(i for i in near if i != candidate)]
        variances = [v for i in members if (v := self.segment.candidates[i].variance) is not None]
        self.kept = Group(
            members=members,
            position=self.placed.positions[row],
            quaternion=self.placed.quaternions([row])[0],
            segment=self.segment,
            variance=min(variances) if variances else 0.0,
            weight=0.0,
            origin_distance=float(self.placed.distances[row]),
        )
        return self._eliminate(far)

    def _eliminate(self, candidates: set[int] | frozenset[int] | list[int]) -> list[list[str]]:
        """Mark these candidates eliminated by feedback; their frame names."""
        rows = sorted(candidates)
        self.placed.table.set_reason(self.segment.candidates, rows, "feedback")
        return [list(self.segment.candidates[i].frames) for i in rows]

    def answered(self, answer: Answer, scene: str) -> tuple[Decision, HistoryEntry | None]:
        """Apply ``answer`` to the group proposed: the decision, and the task's history's
        record of it (None when the answer is refused)."""
        assert self.proposed is not None
        proposed = self.groups[self.proposed].frames
        decision, eliminated = self.apply(answer)
        if isinstance(decision, Refuse):
            return decision, None
        return decision, HistoryEntry(
            timestamp=datetime.now(timezone.utc).isoformat(timespec="seconds"),
            scene=scene,
            segment=self.segment.index,
            feedback=self.settings.feedback,
            proposed=proposed,
            answer=answer,
            eliminated=eliminated,
            restored=list(self.restored),
        )

    def plan_segment(self, group: Group | None) -> PlanSegment:
        """The plan's entry for this segment: settled on ``group``, or unresolved (None)."""
        return PlanSegment(
            index=self.segment.index,
            action_at_end=self.segment.action_at_end,
            status="resolved" if group is not None else "unresolved",
            goal=group.goal if group is not None else None,
            frames=group.frames if group is not None else [],
            asked=self.asked,
        )


def refusal(
    standing: Ask | AskRule | None, q: Question | None, feedback: Feedback, answer: Answer
) -> list[Event]:
    """The events refusing an answer (none: it is usable): no question stands, or the
    feedback mode does not take its kind; ``standing`` is the question asked, if any."""
    if standing is None or q is None or q.proposed is None:
        return [Invalid("there is no question to answer")]
    if not ANSWERS.accepts(feedback, answer.kind):
        offered = ", ".join(ANSWERS.offered(feedback))
        return [Invalid(f"--feedback {feedback} takes {offered}"), standing]
    return []


@dataclass(frozen=True)
class Opening:
    """Opens a task's segments as questions in a scene.

    Attributes:
        model: The session's copy of the task.
        source: The scene's source, as messages name it.
        settings: Grouping and feedback.
        static: Frames that stay put (the base, and those where every demonstration had them).
        tables: Each segment's candidates as columns, read once.
    """

    model: TaskModel
    source: str
    settings: QuerySettings
    static: set[str]
    tables: list[CandidateTable]

    @classmethod
    def of(
        cls, model: TaskModel, source: str, settings: QuerySettings, poses: dict[str, FloatArray]
    ) -> Opening:
        """The opening of ``model``'s segments in the scene whose frames are at ``poses``."""
        # Frames where every demonstration started with them: they stay put.
        static = static_frames(poses, starting_poses(model), model.base_frame)
        # Each segment's candidates as columns (what answers change is not in them).
        return cls(
            model,
            source,
            settings,
            static,
            [CandidateTable.of(s.candidates) for s in model.segments],
        )

    def __call__(self, index: int, world: World, previous: set[str]) -> Question:
        """Segment ``index`` (0-based) in ``world``, with the temporal prior's frames."""
        segment = self.model.segments[index]
        placed = place_candidates(
            segment,
            world.free_poses(),
            self.model.base_frame,
            self.source,
            previous=previous,
            static=self.static,
            demonstrations=len(self.model.demonstrations),
            table=self.tables[index],
        )
        return Question(segment, placed, self.settings)
