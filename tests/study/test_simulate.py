"""lira simulate on the sample tasks: never a wrong goal, never a lost frame, questions near the floor."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from lira_cli.demo.roles import RoleSpec
from lira_cli.model import Feedback, TaskModel, load_model
from lira_cli.query import QuerySettings, Session, load_scene
from lira_cli.sim.tasks import TASKS
from lira_cli.study import TruthfulTeacher, simulate
from tests.support import SAMPLES, Lira


@pytest.mark.parametrize("name", sorted(TASKS))
def test_simulate_never_executes_a_wrong_goal_and_stays_near_the_floor(
    lira: Lira, learned: dict[str, Path], name: str
) -> None:
    result = lira("simulate", learned[name], "--scenes", "60", "--seed", "3", "--json")

    assert result.exit_code == 0, result.stderr
    report = json.loads(result.stdout)
    truth = {str(i): frames for i, frames in enumerate(TASKS[name].answer, start=1)}
    assert report["intended"] == truth  # the default teacher means the sample's answers
    for mode in report["modes"]:
        assert mode["scenes"] == 60
        assert mode["wrong_goals"] == 0, mode
        assert mode["true_frames_eliminated"] == 0, mode
        assert mode["failed"] == 0, mode
        assert mode["questions_mean"] <= 1.1 * mode["floor_mean"] + 1e-9, mode
    label = report["modes"][0]
    assert label["feedback"] == "label"
    assert label["kinesthetic_mean"] >= label["floor_mean"] * 0.5


def test_simulate_prints_a_table_and_takes_the_intended_frames(
    lira: Lira, learned: dict[str, Path]
) -> None:
    result = lira(
        "simulate",
        learned["cup"],
        "--scenes",
        "20",
        "--feedback",
        "push",
        "--intended",
        "2=coaster",
    )

    assert result.exit_code == 0, result.stderr
    assert "intended: segment 1 cup, segment 2 coaster" in result.stdout
    assert "questions mean" in result.stdout
    assert "push" in result.stdout
    assert "label" not in result.stdout.split("questions mean")[1]
    bad = lira("simulate", learned["cup"], "--intended", "2=nothing")
    assert bad.exit_code == 2
    assert "segment 2 has no such candidate" in bad.stderr


def _user_study(learned: dict[str, Path], settings: QuerySettings) -> tuple[list[int], Session]:
    """The paper's user study: one demonstration, then scenarios 2 to 4 in a row."""
    model = load_model(learned["stacking"])
    meant = dict(enumerate(TASKS["stacking"].answer, start=1))
    teacher = TruthfulTeacher(meant, settings.feedback, settings.group_radius)
    asked = []
    for scenario in ("scenario_2", "scenario_3", "scenario_4"):
        scene = load_scene(SAMPLES / "stacking" / "scenes" / f"{scenario}.json", RoleSpec())
        s = Session(model, scene, settings)
        s.start()
        while s.pending is not None or s.pending_rule is not None:
            if s.pending_rule is not None:
                s.answer(teacher.answer_rule(s, s.pending_rule))
                continue
            assert s.pending is not None
            assert s.pending.segment in (2, 4, 6)  # grasps are settled by the manipulation prior
            s.answer(teacher.answer(s, s.pending))
        assert [p.frames[0] for p in s.plan] == [meant[p.index] for p in s.plan]
        asked.append(s.questions)
        model = s.model
    return asked, s


def test_the_user_study_asks_once_per_ambiguous_place_segment_by_segment(
    learned: dict[str, Path],
) -> None:
    asked, _ = _user_study(learned, QuerySettings(rules=False))

    assert asked == [3, 2, 0]


@pytest.mark.parametrize("mode", ["label", "push", "move"])
def test_the_user_study_asks_one_rule_for_the_three_boxes(
    learned: dict[str, Path], mode: Feedback
) -> None:
    asked, last = _user_study(learned, QuerySettings(feedback=mode))

    # Scenario 2: "does every box go on the box it was put on?" once; then the rule is a fact.
    assert asked == [1, 0, 0]
    assert all(a <= b for a, b in zip(asked, [3, 2, 0], strict=True))
    rules = [h.rule for h in last.model.history if h.rule is not None]
    assert [(r.relation, [s.segment for s in r.segments]) for r in rules] == [
        ("released-on", [2, 4, 6])
    ]


def test_simulate_asks_stacking_below_the_per_segment_floor(
    lira: Lira, learned: dict[str, Path]
) -> None:
    result = lira("simulate", learned["stacking"], "--scenes", "30", "--seed", "0", "--json")

    assert result.exit_code == 0, result.stderr
    for mode in json.loads(result.stdout)["modes"]:
        assert mode["questions_mean"] < mode["floor_mean"], mode
        assert mode["wrong_goals"] == 0, mode
        assert mode["true_frames_eliminated"] == 0, mode
        assert mode["failed"] == 0, mode


def _per_scene(model: TaskModel, rules: bool, **kwargs: Any) -> dict[str, list[int]]:
    report = simulate(
        model,
        "task",
        scenes=25,
        seed=1,
        modes=["label", "push", "move"],
        settings=QuerySettings(rules=rules),
        **kwargs,
    )
    for mode in report.modes:
        assert mode.summary()["wrong_goals"] == 0
        assert mode.summary()["true_frames_eliminated"] == 0
    return {m.feedback: [s.questions for s in m.scenes] for m in report.modes}


def test_a_rule_false_for_one_segment_costs_at_most_one_question(
    learned: dict[str, Path],
) -> None:
    # The teacher meant box_5 in segment 4: the rule named box_4 there, and is refused.
    model = load_model(learned["stacking"])
    with_rules = _per_scene(model, True, intended={4: ["box_5"]})
    one_by_one = _per_scene(model, False, intended={4: ["box_5"]})

    for mode, questions in with_rules.items():
        assert all(q <= alone + 1 for q, alone in zip(questions, one_by_one[mode], strict=True)), (
            mode
        )


@pytest.mark.parametrize("name", ["cup", "fruit", "boxes", "cucumber_box"])
def test_where_segments_share_no_relation_the_questions_are_the_same(
    learned: dict[str, Path], name: str
) -> None:
    model = load_model(learned[name])

    assert _per_scene(model, True) == _per_scene(model, False)
