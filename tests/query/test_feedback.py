"""The teacher's answers: what label, push, move and skip eliminate, and which answers are refused."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lira_cli.model import Answer
from lira_cli.query import Ask, Invalid, Resolved
from tests.query import teacher
from tests.support import goal_position, triple


def test_label_no_eliminates_the_proposed_group_only(learned: dict[str, Path]) -> None:
    s = teacher.broken_stack(learned)
    assert s.pending is not None
    # Proposed first: the goal 3 cm above the orange box's origin, not 8 cm above the green one's.
    assert s.pending.group == [["box_orange"]]
    assert s.pending.reason == "proposed first: its goal is 3 cm from box_orange's origin"

    events = s.answer(Answer(kind="no"))

    assert [type(e) for e in events][:1] == [Resolved]
    assert isinstance(events[0], Resolved)
    assert events[0].group == [["box_green"]]
    entry = s.model.history[-1]
    assert entry.answer.kind == "no"
    assert entry.proposed == [["box_orange"]]
    assert entry.eliminated == [["box_orange"]]
    assert entry.scene.endswith("stack_broken.json")
    assert entry.feedback == "label"
    orange = next(c for c in s.model.segments[1].candidates if c.frames == ["box_orange"])
    assert (orange.status, orange.reason) == ("eliminated", "feedback")


def test_a_push_the_wrong_way_is_refused_and_changes_nothing(learned: dict[str, Path]) -> None:
    s = teacher.broken_stack(learned, "push")
    green = teacher.true_goal(s, ["box_green"])
    assert s.pending is not None
    away = triple(goal_position(s.pending.goal) - green)

    events = s.answer(Answer(kind="push", direction=away))

    assert isinstance(events[0], Invalid)
    assert "direction" in events[0].message
    assert events[1] == s.pending
    assert s.model.history == []
    assert [type(e) for e in s.answer(Answer(kind="push", direction=(0.0, 0.0, 0.0)))] == [
        Invalid,
        Ask,
    ]


def test_a_huge_push_is_only_a_direction(learned: dict[str, Path]) -> None:
    s = teacher.broken_stack(learned, "push")
    green = teacher.true_goal(s, ["box_green"])
    assert s.pending is not None
    towards = green - goal_position(s.pending.goal)
    huge = triple(towards / np.abs(towards).max() * 1e308)

    events = s.answer(Answer(kind="push", direction=huge))

    assert isinstance(events[0], Resolved)
    assert events[0].group == [["box_green"]]


def test_a_move_far_from_every_goal_asks_again(learned: dict[str, Path]) -> None:
    s = teacher.broken_stack(learned, "move")

    events = s.answer(Answer(kind="move", position=(2.0, 2.0, 2.0)))

    assert isinstance(events[0], Invalid)
    assert "no candidate goal within 0.080 m" in events[0].message
    assert s.pending is not None
    assert s.model.history == []
    orange = teacher.true_goal(s, ["box_orange"])
    events = s.answer(Answer(kind="move", position=triple(orange + 0.03)))
    assert isinstance(events[0], Resolved)
    assert events[0].group == [["box_orange"]]


def test_skip_leaves_the_segment_unresolved_and_learns_nothing(learned: dict[str, Path]) -> None:
    s = teacher.broken_stack(learned)

    events = s.answer(Answer(kind="skip"))

    assert events[0] == Resolved(segment=2, group=None, goal=None, asked=True)
    assert s.plan[1].status == "unresolved"
    assert s.model.history[-1].eliminated == []
    assert len(s.model.segments[1].valid()) == 2
