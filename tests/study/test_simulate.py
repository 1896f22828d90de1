"""lira simulate on the sample tasks: never a wrong goal, never a lost frame, questions near the floor."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from lira_cli.demo.roles import RoleSpec
from lira_cli.model import load_model
from lira_cli.query import QuerySettings, Session, load_scene
from lira_cli.sim.tasks import TASKS
from lira_cli.study import TruthfulTeacher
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


def test_the_user_study_asks_once_per_ambiguous_place(learned: dict[str, Path]) -> None:
    # The paper's user study: one demonstration, then scenarios 2 to 4 in a row, label feedback.
    model = load_model(learned["stacking"])
    meant = dict(enumerate(TASKS["stacking"].answer, start=1))
    teacher = TruthfulTeacher(meant, "label", 0.025)
    asked = []
    for scenario in ("scenario_2", "scenario_3", "scenario_4"):
        scene = load_scene(SAMPLES / "stacking" / "scenes" / f"{scenario}.json", RoleSpec())
        s = Session(model, scene, QuerySettings())
        s.start()
        while s.pending is not None:
            assert s.pending.segment in (2, 4, 6)  # grasps are settled by the manipulation prior
            s.answer(teacher.answer(s, s.pending))
        assert [p.frames[0] for p in s.plan] == [meant[p.index] for p in s.plan]
        asked.append(s.questions)
        model = s.model

    assert asked[0] <= 3
    assert sum(asked) <= 6
    assert asked == [3, 2, 0]
