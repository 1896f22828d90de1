"""Rule questions: one question for several segments that share a relation, never a guess."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from lira_cli.demo.roles import RoleSpec
from lira_cli.learn.history import undo
from lira_cli.model import Answer, Feedback, TaskModel, load_model
from lira_cli.query import Ask, AskRule, QuerySettings, Resolved, Scene, Session, load_scene
from lira_cli.query.relations import relations
from lira_cli.query.rules import cost, saving
from tests.query import teacher
from tests.support import SAMPLES, goal_position


def _scene(name: str) -> Scene:
    return load_scene(SAMPLES / "stacking" / "scenes" / f"{name}.json", RoleSpec())


def _rule(s: Session) -> AskRule:
    events = s.start()
    assert isinstance(events[-1], AskRule), events[-1]
    assert s.pending_rule is events[-1]
    assert s.pending is None  # a front end that knows no rule questions stops, never answers one
    return events[-1]


def _standing(s: Session) -> Ask | None:
    """The segment question standing (a function: the session changes it as it is answered)."""
    return s.pending


def test_the_vocabulary_names_what_each_box_was_released_on(learned: dict[str, Path]) -> None:
    found = {r.name: r.picks for r in relations(load_model(learned["stacking"]))}

    assert found["released-on"] == {2: "box_2", 4: "box_4", 6: "box_6"}
    assert found["grasped"] == {1: "box_1", 3: "box_3", 5: "box_5"}
    assert found["last-moved"][4] == "box_3"
    assert "frame:panda_link0" in found


def test_one_rule_question_names_every_goal_and_a_yes_settles_them_all(
    learned: dict[str, Path],
) -> None:
    s = Session(load_model(learned["stacking"]), _scene("scenario_2"))
    rule = _rule(s)

    assert rule.segments == [2, 4, 6]
    assert rule.frames == [["box_2"], ["box_4"], ["box_6"]]
    assert rule.relation == "released-on"
    assert rule.question.startswith("segments 2, 4 and 6: the goal on the object each released")
    assert rule.question.endswith("box_2, box_4, box_6. Is that right for all three?")
    assert "expected to save" in rule.reason
    assert rule.first.segment == 2
    assert rule.first.group == rule.groups[0]
    events = s.answer(Answer(kind="yes"))

    assert s.finished
    assert s.questions == 1
    resolved = {e.segment: e for e in events if isinstance(e, Resolved)}
    for segment, goal in zip(rule.segments, rule.goals, strict=True):
        # Exactly the goal the question named: computed in the scene as it was then.
        assert resolved[segment].rule == 1
        assert resolved[segment].asked
        assert np.array_equal(goal_position(resolved[segment].goal), goal_position(goal))
    teacher.assert_truthful_plan(s, "stacking")
    record, *yeses = s.model.history
    assert record.rule is not None
    assert record.answer.kind == "yes"
    assert record.eliminated == []
    assert [(h.segment, h.answer.kind, h.by_rule) for h in yeses] == [
        (2, "yes", 1),
        (4, "yes", 1),
        (6, "yes", 1),
    ]


def test_a_no_settles_nothing_and_the_segments_are_asked_one_by_one(
    learned: dict[str, Path],
) -> None:
    s = Session(load_model(learned["stacking"]), _scene("scenario_2"))
    _rule(s)

    events = s.answer(Answer(kind="no"))

    assert s.pending is not None
    assert events == [s.pending]
    assert s.pending.segment == 2
    assert s.plan[-1].index == 1  # nothing settled by the no
    assert len(s.model.history) == 1
    refused = s.model.history[0]
    assert refused.rule is not None
    assert refused.answer.kind == "no"
    assert refused.eliminated == []
    # The truthful answers from here: one question per segment, and no rule again.
    while (ask := _standing(s)) is not None:
        assert s.pending_rule is None
        s.answer(teacher.answer(s, ask, teacher.truth("stacking"), "label"))
    assert s.finished
    assert s.questions == 1 + 3
    teacher.assert_truthful_plan(s, "stacking")


def test_a_refused_rule_is_not_asked_again_in_the_next_scene(learned: dict[str, Path]) -> None:
    # The teacher meant box_5 in segment 4: "every box on the box it was put on" is false.
    truth = {**teacher.truth("stacking"), 4: ["box_5"]}
    model = load_model(learned["stacking"])
    asked = []
    for scenario in ("scenario_2", "scenario_3", "scenario_4"):
        s = Session(model, _scene(scenario))
        s.start()
        while teacher.standing(s) is not None:
            if (rule := s.pending_rule) is not None:
                asked.append(
                    {(k, tuple(f)) for k, f in zip(rule.segments, rule.frames, strict=True)}
                )
            s.answer(teacher.truthful(s, truth, "label"))
        for step in s.plan:
            assert truth[step.index] in step.frames
        model = s.model

    refused = {(2, ("box_2",)), (4, ("box_4",)), (6, ("box_6",))}
    assert asked[0] == refused
    assert not any(refused <= later for later in asked[1:])


@pytest.mark.parametrize("mode", ["push", "move"])
def test_a_correction_answers_the_first_segment_as_its_own_question_would(
    learned: dict[str, Path], mode: Feedback
) -> None:
    # The teacher meant box_3 in segment 2: the rule's first goal is wrong.
    truth = {**teacher.truth("stacking"), 2: ["box_3"]}
    model = load_model(learned["stacking"])
    s = Session(model, _scene("scenario_2"), QuerySettings(feedback=mode))
    rule = _rule(s)
    reply = teacher.rule_answer(s, rule, truth, mode)

    assert reply.kind == mode
    s.answer(reply)

    kinds = [(h.segment, h.answer.kind, h.rule is not None) for h in s.model.history]
    assert kinds[:2] == [(2, "no", True), (2, mode, False)]  # refused, and segment 2 answered
    while s.pending is not None or s.pending_rule is not None:
        assert s.pending is not None  # no rule again in this scene
        s.answer(teacher.answer(s, s.pending, truth, mode))
    one_by_one = Session(model, _scene("scenario_2"), QuerySettings(feedback=mode, rules=False))
    assert s.questions <= teacher.run(one_by_one, truth, mode)
    for step in s.plan:
        assert truth[step.index] in step.frames


def test_a_confirmed_rule_settles_its_segments_in_the_next_scenes_unasked(
    learned: dict[str, Path],
) -> None:
    s = Session(load_model(learned["stacking"]), _scene("scenario_2"))
    _rule(s)
    s.answer(Answer(kind="yes"))

    later = Session(s.model, _scene("scenario_3"))
    events = later.start()

    assert later.finished
    assert later.questions == 0
    teacher.assert_truthful_plan(later, "stacking")
    by_rule = [e.segment for e in events if isinstance(e, Resolved) and e.rule == 1]
    assert by_rule  # segments still ambiguous there, settled by the rule
    assert all(not e.asked for e in events if isinstance(e, Resolved))


def test_a_confirmed_rule_does_not_apply_where_its_frame_is_missing(
    learned: dict[str, Path],
) -> None:
    s = Session(load_model(learned["stacking"]), _scene("scenario_2"))
    _rule(s)
    s.answer(Answer(kind="yes"))
    scene = _scene("scenario_3")
    gone = Scene(
        scene.source, scene.base_frame, {f: p for f, p in scene.frames.items() if f != "box_4"}
    )

    later = Session(s.model, gone)
    events = later.start()

    # Segment 4's frame is not in the scene: the rule does not settle it (its groups do).
    by_rule = {e.segment for e in events if isinstance(e, Resolved) and e.rule is not None}
    assert 4 not in by_rule
    assert 2 not in by_rule or later.plan[1].frames[0] == ["box_2"]


def test_undoing_a_rule_takes_back_every_yes_given_through_it(learned: dict[str, Path]) -> None:
    model = load_model(learned["stacking"])
    s = Session(model, _scene("scenario_2"))
    _rule(s)
    s.answer(Answer(kind="yes"))
    taught: TaskModel = s.model
    assert len(taught.history) == 4

    for number in (1, 3):
        back = undo(taught, number)
        assert back.history == []
        assert back.segments == model.segments


def test_where_no_segments_share_a_relation_no_rule_is_asked(learned: dict[str, Path]) -> None:
    # Fruit: each is released on its crate, but the apple 3 cm higher than the cucumber: the
    # goals do not lie the same way relative to the crates, so no rule names them both.
    for rules in (True, False):
        s = teacher.sample_session(learned["fruit"], "fruit", "crates_shuffled")
        s = Session(s.model, s.scene, QuerySettings(rules=rules))
        assert teacher.run(s, teacher.truth("fruit"), "label") == 2
        assert all(h.rule is None for h in s.model.history)


def test_a_rule_is_asked_only_when_it_saves_questions() -> None:
    assert cost("label", 0, 3) == 1
    assert cost("label", 2, 3) == 2  # the last group is executed unasked
    assert cost("push", 2, 6) == 2
    assert cost("move", 4, 6) == 1
    assert saving([0.99, 0.99, 0.99], [1, 1, 1]) > 1.9
    assert saving([0.5, 0.5], [1, 1]) < 0  # a likely no: one question more on average
    assert saving([0.8, 0.8], [1, 1]) > 0


def test_a_task_answered_before_rules_existed_still_loads(
    learned: dict[str, Path], tmp_path: Path
) -> None:
    s = teacher.sample_session(learned["boxes"], "boxes", "stack_broken")
    teacher.run(s, teacher.truth("boxes"), "label")
    data = json.loads(s.model.model_dump_json())
    for entry in data["history"]:
        del entry["rule"], entry["by_rule"]  # what an older lira wrote
    path = tmp_path / "old.json"
    path.write_text(json.dumps(data))

    old = load_model(path)

    assert old.history
    assert all(h.rule is None and h.by_rule is None for h in old.history)
