"""The rule questions of one session: which to ask, what each answer records.

:mod:`.rules` decides when a rule is worth asking and what it says; a
:class:`RuleBook` keeps, for one :class:`~.session.Session`, the rule asked and
not yet answered, the rules refused and confirmed in its scene, and writes
their answers into the session's history. The session decides what comes next.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from datetime import datetime, timezone

import numpy as np

from ..geometry.transforms import FloatArray
from ..model import Answer, HistoryEntry, TaskModel
from .events import AskRule
from .question import Question
from .relations import Relation, relations
from .rules import Opener, Proposal, next_rule_id, propose, rule_event, rule_record, stored_group
from .settings import QuerySettings
from .world import World


@dataclass
class RuleBook:
    """A session's rule questions.

    Attributes:
        model: The session's working copy of the task, whose history records the answers.
        scene: The scene's source, as the history names it.
        relations: The relations rules are made of (none: no rule is asked).
        ruled_out: Segments of rules refused (or answered for their first segment) in the scene.
        named: Rules confirmed in the scene, and the goal each named per segment.
        proposal: The rule asked and not answered yet.
    """

    model: TaskModel
    scene: str
    settings: QuerySettings
    relations: list[Relation]
    ruled_out: set[int] = field(default_factory=set)
    named: dict[int, dict[int, FloatArray]] = field(default_factory=dict)
    proposal: Proposal | None = None

    @classmethod
    def of(cls, model: TaskModel, scene: str, settings: QuerySettings) -> RuleBook:
        """The rule book of a session of ``model`` (rules asked only if ``settings`` say so)."""
        return cls(model, scene, settings, relations(model) if settings.rules else [])

    def propose(
        self, q: Question, index: int, world: World, previous: set[str], opener: Opener
    ) -> AskRule | None:
        """A rule question from ``q``'s segment (``index``, 0-based) on, when one lowers the
        expected questions; ``q`` then proposes the rule's first group."""
        if not self.relations:
            return None
        proposal = propose(
            self.model,
            self.relations,
            q,
            index,
            world,
            previous,
            opener,
            self.settings,
            excluded=self.ruled_out,
        )
        if proposal is None:
            return None
        q.proposed = q.groups.index(proposal.steps[0].group)
        self.proposal = proposal
        return rule_event(proposal, q.ask(self.settings.feedback), self.model.base_frame)

    @property
    def poses(self) -> list[dict[str, FloatArray]]:
        """Per segment of the pending rule, the free frames' poses when it is executed."""
        return [s.poses for s in self.proposal.steps] if self.proposal else []

    def stored(self, q: Question) -> tuple[int, int] | None:
        """``(rule id, group)`` when confirmed rules settle ``q``: one group, and for a rule
        confirmed in this scene the very goal it named."""
        found = stored_group(self.model.history, q)
        if found is None:
            return None
        named = self.named.get(found[0], {}).get(q.segment.index)
        if named is not None and np.linalg.norm(q.groups[found[1]].position - named) > 1e-6:
            return None
        return found

    def through(self, q: Question, rule_id: int, g: int) -> None:
        """Answer ``q`` yes on group ``g`` through the confirmed rule ``rule_id``, as history."""
        q.proposed = g
        _, entry = q.answered(Answer(kind="yes"), self.scene)
        assert entry is not None
        if rule_id in self.named:
            q.asked = True  # the teacher was asked, through the rule, in this scene
        self.model.history.append(entry.model_copy(update={"by_rule": rule_id}))

    def take(self) -> Proposal:
        """The pending rule, no longer pending."""
        proposal, self.proposal = self.proposal, None
        assert proposal is not None
        return proposal

    def confirm(self, proposal: Proposal, rule: AskRule) -> None:
        """A yes: the rule is a fact of the task, with the goals it named in this scene."""
        record = self._record(proposal, rule, "yes")
        assert record.rule is not None
        self.model.history.append(record)
        self.named[record.rule.id] = {s.segment: s.group.position for s in proposal.steps}

    def refuse(self, proposal: Proposal, rule: AskRule, kind: str) -> None:
        """Any answer but yes: the rule's segments are asked one by one in this scene; a no
        is recorded as the rule's answer."""
        self.ruled_out.update(rule.segments)
        if kind == "no":
            self.model.history.append(self._record(proposal, rule, "no"))

    def judge_first(self, proposal: Proposal, rule: AskRule, q: Question, at: int) -> None:
        """After another answer was taken as the first segment's (``q``'s): when it eliminated
        the first goal named, the rule was wrong too (recorded before that answer, at ``at``)."""
        if q.segment.candidates[proposal.steps[0].candidate].status == "eliminated":
            self.model.history.insert(at, self._record(proposal, rule, "no"))

    def _record(self, proposal: Proposal, rule: AskRule, kind: str) -> HistoryEntry:
        """The history's record of the answer to a rule question (it eliminates nothing)."""
        first = rule.first
        return HistoryEntry(
            timestamp=datetime.now(timezone.utc).isoformat(timespec="seconds"),
            scene=self.scene,
            segment=first.segment,
            feedback=self.settings.feedback,
            proposed=first.group,
            answer=Answer(kind="yes" if kind == "yes" else "no"),
            eliminated=[],
            rule=rule_record(proposal, next_rule_id(self.model.history), self.model.base_frame),
        )
