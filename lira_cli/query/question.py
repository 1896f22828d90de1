"""The open question of one segment: its groups, the one proposed, and what answers remove."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from datetime import datetime, timezone

from ..model import Answer, Feedback, HistoryEntry, PlanSegment, Segment
from .events import Ask
from .feedback import Decision, Keep, Reject, decide
from .grouping import Group, proposal_order
from .settings import QuerySettings


@dataclass
class Question:
    """One segment while its groups are in question.

    Attributes:
        segment: The segment (of the session's copy of the task).
        groups: The groups still in question.
        proposed: Index of the group proposed next, None to propose the most likely.
        asked: The teacher has been asked about this segment.
    """

    segment: Segment
    groups: list[Group]
    proposed: int | None = None
    asked: bool = False

    @property
    def settled(self) -> bool:
        """One group is left: its goal needs no question."""
        return len(self.groups) == 1

    def ask(self, feedback: Feedback) -> Ask:
        """Propose a group (the chosen one, else the most likely)."""
        if self.proposed is None:
            self.proposed = proposal_order(self.groups)[0]
        group = self.groups[self.proposed]
        self.asked = True
        return Ask(
            segment=self.segment.index,
            action=self.segment.action_at_end,
            goal=group.goal,
            group=group.frames,
            groups_left=len(self.groups),
            feedback=feedback,
        )

    def eliminate(self, groups: Iterable[int]) -> list[list[str]]:
        """Mark every member of these groups eliminated by feedback; their frame names."""
        eliminated = []
        for g in sorted(groups):
            for m in self.groups[g].members:
                candidate = self.segment.candidates[m]
                candidate.status = "eliminated"
                candidate.reason = "feedback"
                eliminated.append(list(candidate.frames))
        return eliminated

    def drop(self, groups: Iterable[int], next_group: int | None) -> None:
        """Remove these groups from the question; ``next_group`` is proposed next, if given."""
        dropped = set(groups)
        chosen = self.groups[next_group] if next_group is not None else None
        self.groups = [g for i, g in enumerate(self.groups) if i not in dropped]
        self.proposed = self.groups.index(chosen) if chosen is not None else None

    def apply(self, answer: Answer, settings: QuerySettings) -> tuple[Decision, list[list[str]]]:
        """Decide what ``answer`` means and eliminate accordingly.

        Returns:
            ``(decision, eliminated)``: after a :class:`Keep`, every other group
            is eliminated; after a :class:`Reject`, its groups are eliminated
            and leave the question.
        """
        assert self.proposed is not None
        decision = decide(answer, self.groups, self.proposed, settings)
        if isinstance(decision, Keep):
            others = set(range(len(self.groups))) - {decision.group}
            return decision, self.eliminate(others)
        if isinstance(decision, Reject):
            eliminated = self.eliminate(decision.groups)
            self.drop(decision.groups, decision.next_group)
            return decision, eliminated
        return decision, []

    def history_entry(
        self,
        scene: str,
        feedback: Feedback,
        proposed: list[list[str]],
        answer: Answer,
        eliminated: list[list[str]],
    ) -> HistoryEntry:
        """The record of one answer, for the task's history."""
        return HistoryEntry(
            timestamp=datetime.now(timezone.utc).isoformat(timespec="seconds"),
            scene=scene,
            segment=self.segment.index,
            feedback=feedback,
            proposed=proposed,
            answer=answer,
            eliminated=eliminated,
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
