"""One question for several segments: when to ask a rule, and where a confirmed one applies.

A rule names, for several ambiguous segments at once, the group one
relation (:mod:`.relations`) predicts in each, with the goal each would
get. Its goals are computed in the scene as it will be when each segment is
executed: from the segment asked first, the scene is moved on as if (each
segment settled as lira would settle it, a covered one on the group the
relation names), and the rule stops at the first segment whose goal that
cannot determine (an ambiguous segment where the relation names no group, or
whose relative goal is not the first one's). So the goals a yes executes are
exactly the goals the question named.

A rule is asked only when it lowers the expected number of questions. With
the priors' probability ``p_k`` of the group named in each segment
(:mod:`.priors`, the group weights normalised) and ``c_k`` the questions
that segment costs asked on its own when that group is right, a yes saves
``sum c_k`` questions and a no costs the rule's one question more, so the
rule saves ``prod p_k * sum c_k - 1`` questions on average (the segments'
questions after a no are the ones they would have cost anyway).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Collection, Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import SceneError
from ..geometry.transforms import FloatArray
from ..model import Feedback, HistoryEntry, Rule, RuleSegment, TaskModel
from .events import Ask, AskRule
from .groups import Group
from .question import Question
from .relations import Relation
from .settings import QuerySettings
from .world import World

#: Opens segment ``index`` (0-based) in a world, with the temporal prior's frames.
Opener = Callable[[int, World, set[str]], Question]


@dataclass(frozen=True)
class Step:
    """One segment a rule covers.

    Attributes:
        segment: Its index (1-based).
        candidate: Index in the segment of the candidate the relation names.
        group: The group it is in, whose goal a yes executes.
        probability: The priors' probability of that group.
        cost: Questions the segment takes on its own when that group is right.
        poses: The free frames' poses when the segment is executed.
    """

    segment: int
    candidate: int
    group: Group
    probability: float
    cost: float
    poses: dict[str, FloatArray]

    @property
    def frames(self) -> list[str]:
        """The candidate the relation names."""
        return list(self.group.segment.candidates[self.candidate].frames)


@dataclass(frozen=True)
class Proposal:
    """A rule worth asking."""

    relation: Relation
    steps: list[Step]

    @property
    def probability(self) -> float:
        """The priors' probability that every goal named is right."""
        return math.prod(s.probability for s in self.steps)

    @property
    def saving(self) -> float:
        """Questions the rule saves on average (positive: it is worth asking)."""
        return saving([s.probability for s in self.steps], [s.cost for s in self.steps])

    def pairs(self) -> set[tuple[int, tuple[str, ...]]]:
        """``(segment, candidate frames)`` of every step."""
        return {(s.segment, tuple(s.frames)) for s in self.steps}


def saving(probabilities: Sequence[float], costs: Sequence[float]) -> float:
    """Questions a rule saves on average: with probability ``prod p`` a yes saves the
    ``sum c`` questions of its segments asked one by one; the rule itself is one question."""
    return math.prod(probabilities) * sum(costs) - 1.0


def cost(feedback: Feedback, rank: int, groups: int) -> float:
    """Questions a segment with ``groups`` groups takes when the one at ``rank`` (0-based, in
    proposal order) is right: label asks down the order (the last group is executed
    unasked), a push usually points at the right group next, a move settles it at once."""
    labels = float(min(rank + 1, groups - 1))
    if feedback == "move":
        return 1.0
    if feedback == "push":
        return min(labels, 1.0 if rank == 0 else 2.0)
    return labels


def group_of(q: Question, frames: Sequence[str]) -> int | None:
    """The group of ``q`` holding the valid candidate on ``frames``, if one does."""
    candidates = q.segment.candidates
    for i in q.placed.table.columns.find(frames).tolist():
        if candidates[i].status == "valid":
            return q.group_of(i)
    return None


def confirmed_rules(history: Iterable[HistoryEntry]) -> list[Rule]:
    """The rules the teacher confirmed, facts of the task."""
    return [h.rule for h in history if h.rule is not None and h.answer.kind == "yes"]


def stored_group(history: Iterable[HistoryEntry], q: Question) -> tuple[int, int] | None:
    """``(rule id, group index)`` when the confirmed rules that can be applied in ``q``'s
    segment pick exactly one group there (not a doubtful one)."""
    picked: dict[int, int] = {}
    for rule in confirmed_rules(history):
        for step in rule.segments:
            if step.segment == q.segment.index:
                g = group_of(q, step.frames)
                if g is not None and not q.groups[g].doubtful:
                    picked.setdefault(g, rule.id)
    if len(picked) != 1:
        return None
    ((g, rule_id),) = picked.items()
    return rule_id, g


def _step(
    relation: Relation,
    q: Question,
    reference: FloatArray | None,
    world: World,
    settings: QuerySettings,
) -> Step | None:
    """The step of an ambiguous segment, None when the relation names no group there or its
    relative goal is not the reference's."""
    frame = relation.picks.get(q.segment.index)
    if frame is None or q.any_doubtful:
        return None
    g = group_of(q, [frame])
    if g is None:
        return None
    candidate = int(q.placed.table.columns.find([frame])[0])
    offset = np.array(q.segment.candidates[candidate].relative_goal.position)
    if reference is not None and np.linalg.norm(offset - reference) > settings.group_radius:
        return None
    weights = q.weights
    total = float(weights.sum())
    probability = float(weights[g]) / total if total > 0 else 1.0 / len(q.groups)
    rank = q.order.index(g)
    return Step(
        q.segment.index,
        candidate,
        q.groups[g],
        probability,
        cost(settings.feedback, rank, len(q.groups)),
        world.free_poses(),  # a new dict of arrays the world never changes in place
    )


def look_ahead(
    model: TaskModel,
    relation: Relation,
    first: Question,
    start: int,
    world: World,
    previous: set[str],
    opener: Opener,
    settings: QuerySettings,
) -> list[Step]:
    """The segments the relation settles from ``first`` (segment ``start``, 0-based) on,
    moving a copy of the scene on as each would be executed."""
    world = world.copy()
    steps: list[Step] = []
    reference: FloatArray | None = None
    q: Question | None = first
    for index in range(start, len(model.segments)):
        if q is None:
            try:
                q = opener(index, world, previous)
            except SceneError:
                break
        if q.settled:
            group = q.resolution
        elif (stored := stored_group(model.history, q)) is not None:
            group = q.groups[stored[1]]
        else:
            step = _step(relation, q, reference, world, settings)
            if step is None:
                break
            if reference is None:
                reference = np.array(q.segment.candidates[step.candidate].relative_goal.position)
            steps.append(step)
            group = step.group
        segment = model.segments[index]
        following = model.segments[index + 1] if index + 1 < len(model.segments) else None
        moved = world.advance(segment, following, group.goal)
        previous = {*group.centre_frames, *moved}
        q = None
    return steps


def propose(
    model: TaskModel,
    relations: Sequence[Relation],
    first: Question,
    start: int,
    world: World,
    previous: set[str],
    opener: Opener,
    settings: QuerySettings,
    excluded: Collection[int] = (),
) -> Proposal | None:
    """The rule that saves the most questions on average, from the segment ``first`` asks
    about; None when none saves any.

    The rule's first group is the one the segment would be asked about anyway (the most
    likely, or the one a push pointed at), so a push or a move answers it as it would. A rule is never proposed over a
    segment of ``excluded`` (a rule refused in this scene), nor again over what a refused
    rule claimed.
    """
    if not first.groups:
        return None
    # After a push, the group it pointed at; else the most likely.
    top = first.proposed if first.proposed is not None else first.order[0]
    refused = [
        {(s.segment, tuple(s.frames)) for s in h.rule.segments}
        for h in model.history
        if h.rule is not None and h.answer.kind != "yes"
    ]
    candidates = first.segment.candidates
    # The frames of the valid candidates in the group asked first: few relations name one.
    in_top = {
        candidates[i].frames[0]
        for i in first.groups[top].members
        if len(candidates[i].frames) == 1 and candidates[i].status == "valid"
    }
    best: Proposal | None = None
    for relation in relations:
        frame = relation.picks.get(first.segment.index)
        if frame not in in_top:
            continue
        # A rule settles two segments or more, each one the relation picks a frame in.
        if sum(k >= first.segment.index for k in relation.picks) < 2:
            continue
        steps = look_ahead(model, relation, first, start, world, previous, opener, settings)
        if len(steps) < 2 or any(s.segment in excluded for s in steps):
            continue
        proposal = Proposal(relation, steps)
        if any(claimed <= proposal.pairs() for claimed in refused):
            continue
        if proposal.saving > 1e-9 and (best is None or proposal.saving > best.saving):
            best = proposal
    return best


def _listed(items: Sequence[str]) -> str:
    return items[0] if len(items) == 1 else f"{', '.join(items[:-1])} and {items[-1]}"


def _all(count: int) -> str:
    words = {2: "both", 3: "all three", 4: "all four", 5: "all five", 6: "all six"}
    return words.get(count, f"all {count}")


def describe(relation: Relation, base: str) -> str:
    """What the relation says in a question (the base by its role)."""
    if relation.frame == base:
        return f"the goal at the same place in the robot base ({base}) in each"
    return relation.description


def question_text(proposal: Proposal, base: str) -> str:
    """``segments 2, 4 and 6: the goal on ...: box_2, box_4, box_6. Is that right for all three?``"""
    what = describe(proposal.relation, base)
    names = ", ".join("+".join(s.frames) for s in proposal.steps)
    segments = _listed([str(s.segment) for s in proposal.steps])
    return f"segments {segments}: {what}: {names}. Is that right for {_all(len(proposal.steps))}?"


def reason_text(proposal: Proposal) -> str:
    """Why the rule is asked: what a yes saves, how likely it is, what it saves on average."""
    count = len(proposal.steps)
    one_by_one = sum(s.cost for s in proposal.steps)
    return (
        f"one yes settles {count} segments that would take {one_by_one:g} questions one by one "
        f"if each goal named is right; the priors give that {100 * proposal.probability:.0f} %, "
        f"so asking it is expected to save {proposal.saving:.1f} questions"
    )


def rule_event(proposal: Proposal, first: Ask, base: str) -> AskRule:
    """The question of a proposal; ``first`` is its first segment's question."""
    return AskRule(
        relation=proposal.relation.name,
        description=describe(proposal.relation, base),
        segments=[s.segment for s in proposal.steps],
        frames=[s.frames for s in proposal.steps],
        goals=[s.group.goal for s in proposal.steps],
        groups=[s.group.frames for s in proposal.steps],
        question=question_text(proposal, base),
        reason=reason_text(proposal),
        feedback=first.feedback,
        first=first,
    )


def rule_record(proposal: Proposal, rule_id: int, base: str) -> Rule:
    """What the task stores of a rule that was asked."""
    return Rule(
        id=rule_id,
        relation=proposal.relation.name,
        description=describe(proposal.relation, base),
        segments=[
            RuleSegment(segment=s.segment, frames=s.frames, goal=s.group.goal)
            for s in proposal.steps
        ],
    )


def next_rule_id(history: Iterable[HistoryEntry]) -> int:
    """A number no rule of the task has."""
    return max((h.rule.id for h in history if h.rule is not None), default=0) + 1
