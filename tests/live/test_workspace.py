"""A question whose goal lies outside the workspace is still a question: asked with the arm
where it is (label), passed over (push, move); the query stops only when no group is left."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from lira_cli.live.robot import Robot
from lira_cli.model import Pose, load_model
from lira_cli.robots.robot import SimRobot
from lira_cli.sim.tasks import TASKS
from tests.live.servers import sim_robot
from tests.support import Lira, copy_task


def _events(stdout: str) -> list[dict[str, Any]]:
    return [json.loads(line) for line in stdout.splitlines() if line.strip()]


def _query(lira: Lira, task: Path, address: str, mode: str, stdin: str = "") -> Any:
    return lira(
        "query", task, "--scene", address, "--robot", address, "--execute", "--feedback", mode,
        "--protocol", "jsonl", "--answer-wait", "1.5", stdin=stdin,
    )  # fmt: skip


def _inside(robot: SimRobot, goal: dict[str, Any], low: np.ndarray, high: np.ndarray) -> bool:
    p = np.array(goal["position"])
    return bool((p >= low).all() and (p <= high).all())


def test_a_no_whose_next_goal_is_outside_the_workspace_asks_it_without_moving_the_arm(
    lira: Lira, stacking: Path, tmp_path: Path
) -> None:
    task = copy_task(stacking, tmp_path)
    # Scenario 2, segment 2: no to box 2; the next two groups lie beyond the table's edge.
    answers = ["no", "no", "no"] + ["yes"] * 6
    stdin = "".join(json.dumps({"answer": a}) + "\n" for a in answers)
    with sim_robot("scenario_2", speed=0.6) as robot:
        result = _query(lira, task, robot.address, "label", stdin)
    assert result.exit_code == 0, result.stderr
    said = _events(result.stdout)
    assert said[-1]["event"] == "done"
    stays = [line for line in result.stderr.splitlines() if "the arm stays where it is" in line]
    assert len(stays) >= 2
    assert all("lies outside the workspace" in line for line in stays)
    asked = [e for e in said if e["event"] == "ask" and e["segment"] == 2]
    sent = [e["goal"]["position"] for e in said if e["event"] == "goal_sent"]
    # Every question was asked; only the goals inside the workspace were sent.
    assert len(asked) == 3
    assert len([e for e in asked if e["goal"]["position"] in sent]) == 1
    assert load_model(task).progress == []


def test_push_passes_over_a_goal_outside_the_workspace_and_asks_the_next(
    lira: Lira, stacking: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    task = copy_task(stacking, tmp_path)
    outside = Robot.outside

    # Segment 2's likeliest goal (on box 2, at 0.4 0.0 0.08 in this scene) said to be outside.
    def near_box_2(self: Robot, goal: Pose) -> str | None:
        if np.allclose(goal.position, (0.4, 0.0, 0.08), atol=0.01):
            return "the goal 0.400 0.000 0.080 lies outside the workspace (a test's)"
        return outside(self, goal)

    monkeypatch.setattr(Robot, "outside", near_box_2)
    with sim_robot("scenario_2", speed=0.6) as robot:
        result = _query(lira, task, robot.address, "push")
    assert result.exit_code == 0, result.stderr
    said = _events(result.stdout)
    passed = [e for e in said if e["event"] == "passed_over"]
    assert {e["segment"] for e in passed} == {2}
    assert ["box_2"] in passed[0]["group"]  # then the groups beyond the table's edge
    assert all("outside the workspace" in e["reason"] for e in passed)
    sent = [e["goal"]["position"] for e in said if e["event"] == "goal_sent"]
    assert not any(np.allclose(p, (0.4, 0.0, 0.08), atol=0.01) for p in sent)
    # The next group was asked (and, no hand on the arm, taken as a yes).
    asks = [e for e in said if e["event"] == "ask" and e["segment"] == 2]
    assert len(asks) == 1
    assert ["box_2"] not in asks[0]["group"]


def test_when_every_group_is_passed_over_the_query_stops_saying_what_to_do(
    lira: Lira, stacking: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    task = copy_task(stacking, tmp_path)
    outside = Robot.outside

    def placing(self: Robot, goal: Pose) -> str | None:  # every goal above a box's top
        if goal.position[2] > 0.06:
            return f"the goal {goal.position[2]:.3f} high lies outside the workspace (a test's)"
        return outside(self, goal)

    monkeypatch.setattr(Robot, "outside", placing)
    with sim_robot("scenario_2", speed=0.6) as robot:
        result = _query(lira, task, robot.address, "move")
        assert robot.arm.actions == ["grasp"]  # segment 1 was executed, nothing after it
    assert result.exit_code == 1
    [line] = [x for x in result.stderr.splitlines() if x.startswith("lira: error:")]
    assert "segment 2: every goal left for it lies outside the workspace" in line
    assert "--feedback label" in line
    assert "--workspace-margin" in line
    said = _events(result.stdout)
    assert [e["event"] for e in said][-3:] == ["hold", "error", "done"]
    assert len([e for e in said if e["event"] == "passed_over"]) >= 2
    # The grasp of segment 1 is kept: the same command resumes after it.
    [progress] = load_model(task).progress
    assert [p.index for p in progress.segments] == [1]
    assert TASKS  # the sample's scenes, unchanged
