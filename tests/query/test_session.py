"""Query sessions on the paper's validation tasks: how many questions, and what is learned."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

from lira_cli.demo.roles import RoleSpec
from lira_cli.geometry.transforms import mean_quaternion
from lira_cli.learn.ranking import reason_codes
from lira_cli.model import Feedback, load_model
from lira_cli.query import QuerySettings, Resolved, Session, load_scene
from lira_cli.sim.tasks import TASKS
from tests.query import teacher
from tests.support import SAMPLES, goal_position

MODES: tuple[Feedback, ...] = ("label", "push", "move")


def test_cup_moved_off_the_coaster_needs_no_question_for_the_grasp(
    learned: dict[str, Path],
) -> None:
    s = teacher.sample_session(learned["cup"], "cup", "cup_moved")

    events = s.start()

    resolved = [e for e in events if isinstance(e, Resolved)]
    assert resolved[0].segment == 1
    assert resolved[0].asked is False
    assert resolved[0].group == [["cup"]]
    # The cup's new place, not the coaster's.
    cup = load_scene(SAMPLES / "cup" / "scenes" / "cup_moved.json", RoleSpec()).frames["cup"]
    assert np.linalg.norm(goal_position(resolved[0].goal) - cup[:3, 3]) < 0.04
    assert s.questions == 0


@pytest.mark.parametrize("mode", ["label", "push", "move"])
def test_box_stacking_asks_only_once_the_stack_is_broken(
    learned: dict[str, Path], mode: Feedback
) -> None:
    model = load_model(learned["boxes"])
    asked = []
    for scene in ("stack_moved", "stack_broken", "broken_again"):
        s = Session(
            model,
            load_scene(SAMPLES / "boxes" / "scenes" / f"{scene}.json", RoleSpec()),
            QuerySettings(feedback=mode),
        )
        asked.append(teacher.run(s, teacher.truth("boxes"), mode))
        teacher.assert_truthful_plan(s, "boxes")
        model = s.model

    assert asked == [0, 1, 0]
    assert [c.frames for c in model.segments[1].valid()] == [["box_orange"]]


@pytest.mark.parametrize("mode", MODES)
def test_fruit_into_four_crates_asks_once_per_place(
    learned: dict[str, Path], mode: Feedback
) -> None:
    s = teacher.sample_session(learned["fruit"], "fruit", "crates_shuffled", mode)

    # The crate whose goal lies nearest its origin is proposed first, and is the right one.
    assert teacher.run(s, teacher.truth("fruit"), mode) == 2

    teacher.assert_truthful_plan(s, "fruit")
    assert [h.segment for h in s.model.history] == [2, 4]
    assert all(h.answer.kind == "yes" for h in s.model.history)


def test_push_and_move_need_fewer_questions_than_label_when_the_prior_is_wrong(
    learned: dict[str, Path],
) -> None:
    # A teacher who means the robot base in segment 2: its goal is far from its origin, so
    # it is proposed last.
    truth = {**teacher.truth("fruit"), 2: ["fr3_link0"]}
    counts = {}
    for mode in MODES:
        s = teacher.sample_session(learned["fruit"], "fruit", "crates_shuffled", mode)
        counts[mode] = teacher.run(s, truth, mode)
        assert s.plan[1].frames == [["fr3_link0"]]

    assert counts == {"label": 6, "push": 3, "move": 2}


@pytest.mark.parametrize(("mode", "questions"), [("label", 1), ("push", 1), ("move", 1)])
def test_cucumber_between_two_edges_generalises_to_other_boxes(
    learned: dict[str, Path], mode: Feedback, questions: int
) -> None:
    first = teacher.sample_session(learned["cucumber_box"], "cucumber_box", "bigger_box", mode)

    assert teacher.run(first, teacher.truth("cucumber_box"), mode) == questions
    assert first.plan[1].frames == [["box_left", "box_right"]]
    assert [c.frames for c in first.model.segments[1].valid()] == [["box_left", "box_right"]]

    second = Session(
        first.model,
        load_scene(SAMPLES / "cucumber_box" / "scenes" / "other_box.json", RoleSpec()),
        QuerySettings(feedback=mode),
    )
    assert teacher.run(second, teacher.truth("cucumber_box"), mode) == 0
    goal = goal_position(second.plan[1].goal)
    scene = load_scene(SAMPLES / "cucumber_box" / "scenes" / "other_box.json", RoleSpec()).frames
    middle = (scene["box_left"][:3, 3] + scene["box_right"][:3, 3]) / 2
    assert np.linalg.norm(goal[:2] - middle[:2]) < 0.01


@pytest.mark.parametrize("name", ["cup", "boxes", "fruit"])
@pytest.mark.parametrize("mode", ["label", "push", "move"])
def test_knowledge_grows_across_scenes(learned: dict[str, Path], name: str, mode: Feedback) -> None:
    model = load_model(learned[name])
    scenes = list(TASKS[name].scenes)
    scenes += scenes[:1]  # and once more where it started
    counts = [[len(s.valid()) for s in model.segments]]
    for scene in scenes:
        s = Session(
            model,
            load_scene(SAMPLES / name / "scenes" / f"{scene}.json", RoleSpec()),
            QuerySettings(feedback=mode),
        )
        teacher.run(s, teacher.truth(name), mode)
        teacher.assert_truthful_plan(s, name)
        model = s.model
        # The statuses the session's arrays hold are the ones the task saves.
        for segment, table in zip(model.segments, s._open.tables, strict=True):
            assert (
                table.codes.tolist()
                == reason_codes([c.reason for c in segment.candidates]).tolist()
            )
        counts.append([len(seg.valid()) for seg in model.segments])
        for index, right in teacher.truth(name).items():
            assert right in [c.frames for c in model.segments[index - 1].valid()]
    for before, after in itertools.pairwise(counts):
        assert all(a <= b for a, b in zip(after, before, strict=True))


def test_goals_have_one_sign_and_no_negative_zeros(learned: dict[str, Path]) -> None:
    assert mean_quaternion([[-1.0, 0.0, 0.0, 0.0]]).tolist() == [1.0, 0.0, 0.0, 0.0]
    s = teacher.sample_session(learned["boxes"], "boxes", "stack_moved")
    s.start()
    for step in s.plan:
        assert step.goal is not None
        q = step.goal.orientation
        assert not any(str(v) == "-0.0" for v in q)
        first = next(v for v in (q[3], q[0], q[1], q[2]) if abs(v) > 1e-12)
        assert first > 0
