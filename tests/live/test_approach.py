"""``--approach M``: each goal reached from M above it (up, over, down), as a physical arm must
be sent to a grasp; the protocol still says one ``goal_sent`` a goal."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lira_cli.robots.robot import SimRobot
from lira_cli.sim.motion import translate
from lira_cli.sim.tasks import BOX, TASKS
from tests.live.servers import sim_robot
from tests.support import Lira, assert_clean_failure, query_jsonl


class Heard:
    """Every distinct goal the robot received, in order."""

    def __init__(self, robot: SimRobot) -> None:
        self.goals: list[np.ndarray] = []
        original = robot.server.on_message_data

        def listen(client: object, channel: int, data: bytes) -> None:
            original(client, channel, data)
            goal = robot.arm.goal
            if goal is not None and (
                not self.goals or not np.allclose(self.goals[-1], goal[:3, 3])
            ):
                self.goals.append(goal[:3, 3].copy())

        robot.server.on_message_data = listen  # type: ignore[method-assign,assignment]


def test_with_approach_the_arm_goes_up_over_and_down_to_each_goal(
    lira: Lira, stacking: Path
) -> None:
    with sim_robot(speed=0.6) as robot:
        heard = Heard(robot)
        args: list[str | Path] = [stacking, "--scene", robot.address, "--robot", robot.address, "--execute",
                "--dry-run", "--approach", "0.1"]  # fmt: skip
        result, said = query_jsonl(lira, args, ["quit"])
    assert result.exit_code == 130, result.stderr
    sent = [np.array(e["goal"]["position"]) for e in said if e["event"] == "goal_sent"]
    assert len(sent) == 2  # segment 1's goal, segment 2's proposal: one event a goal
    grasp, asked = sent
    # home (0.45 m up) is above grasp + 0.1: over the grasp at home's height, down to 0.1
    # above it, then to it; then up from the grasp to 0.1 above the proposed goal, over it,
    # and down
    expected = [
        [grasp[0], grasp[1], 0.45], [grasp[0], grasp[1], grasp[2] + 0.1], grasp,
        [grasp[0], grasp[1], asked[2] + 0.1], [asked[0], asked[1], asked[2] + 0.1], asked,
    ]  # fmt: skip
    assert len(heard.goals) == len(expected)  # the hold at the end: where the arm rests, asked
    assert np.allclose(np.array(heard.goals), np.array(expected, dtype=float), atol=2e-3)


def test_the_travel_height_clears_the_highest_frame_of_the_scene(
    lira: Lira, stacking: Path
) -> None:
    # box_3 already stands on box_4: its top, 10 cm up, is higher than the proposed place
    layout = dict(TASKS["stacking"].scenes["scenario_2"])
    layout["box_3"] = layout["box_4"] @ translate((0.0, 0.0, BOX))
    robot = SimRobot(layout, speed=0.6)
    try:
        heard = Heard(robot)
        args: list[str | Path] = [stacking, "--scene", robot.address, "--robot", robot.address, "--execute",
                "--dry-run", "--approach", "0.1"]  # fmt: skip
        result, said = query_jsonl(lira, args, ["quit"])
    finally:
        robot.stop()
    assert result.exit_code == 130, result.stderr
    grasp, asked = [np.array(e["goal"]["position"]) for e in said if e["event"] == "goal_sent"]
    top = float(layout["box_3"][2, 3])
    assert top > asked[2]
    # up from the grasp to 0.1 above the stack's top (not above the place), over, down to 0.1
    # above the place, then to it
    travel = top + 0.1
    after = next(i for i, g in enumerate(heard.goals) if np.allclose(g, grasp, atol=2e-3)) + 1
    expected = [
        [grasp[0], grasp[1], travel], [asked[0], asked[1], travel],
        [asked[0], asked[1], asked[2] + 0.1], asked,
    ]  # fmt: skip
    assert np.allclose(np.array(heard.goals[after:]), np.array(expected, dtype=float), atol=2e-3)


def test_a_negative_approach_is_refused_before_anything_is_read(lira: Lira, stacking: Path) -> None:
    result = lira("query", stacking, "--scene", "ws://127.0.0.1:9", "--approach", "-0.1")
    assert_clean_failure(result, 2, "--approach must not be negative, got -0.1")
