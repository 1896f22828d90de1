"""Live queries that cannot go on: each is one line, the arm is told to hold where it is (when
still connected), and the task keeps every answer given."""

from __future__ import annotations

import _thread
import json
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import foxglove
import numpy as np
import pytest

from lira_cli.model import load_model
from lira_cli.robots.robot import SimRobot
from lira_cli.sim.tasks import HOME, TASKS
from tests.live.servers import eventually, old_bridge, sim_robot
from tests.live.test_robot import assert_stacked, file_answers
from tests.support import Lira, copy_task

YES = '{"answer": "yes"}\n' * 6


def _when(condition: Callable[[], bool], then: Callable[[], None]) -> threading.Thread:
    """Do ``then`` (once) as soon as ``condition`` holds, from another thread (at most 60 s)."""

    def watch() -> None:
        deadline = time.monotonic() + 60.0
        while not condition() and time.monotonic() < deadline:
            time.sleep(0.005)
        if condition():
            then()

    thread = threading.Thread(target=watch, daemon=True)
    thread.start()
    return thread


def _from_home(robot: SimRobot) -> float:
    return float(np.linalg.norm(robot.arm.ee[:3, 3] - HOME[:3, 3]))


def _query(lira: Lira, task: Path, address: str, *extra: str, stdin: str = YES) -> Any:
    return lira(
        "query", task, "--scene", address, "--robot", address, "--execute",
        "--protocol", "jsonl", "--wait", "2", *extra, stdin=stdin,
    )  # fmt: skip


def _error_lines(stderr: str) -> list[str]:
    return [line for line in stderr.splitlines() if line.startswith("lira: error:")]


def _events(stdout: str) -> list[dict[str, Any]]:
    return [json.loads(line) for line in stdout.splitlines() if line.strip()]


def test_a_connection_dropped_during_a_motion_keeps_the_answers(
    lira: Lira, stacking: Path, tmp_path: Path
) -> None:
    task = copy_task(stacking, tmp_path)
    with sim_robot(speed=0.3) as robot:
        # Goals: segment 1, the question of segment 2; the third is segment 3's, after the yes.
        _when(lambda: robot.arm.goals >= 3, robot.server.stop)
        result = _query(lira, task, robot.address)
    assert result.exit_code == 1
    [line] = _error_lines(result.stderr)
    assert robot.address in line
    assert "connection was lost" in line or "closed the connection" in line
    model = load_model(task)
    assert [h.answer.kind for h in model.history] == ["yes"]
    [progress] = model.progress
    assert progress.scene == robot.address
    assert [p.index for p in progress.segments] == [1, 2]
    # The bridge is back, the boxes where the robot left them: the query resumes at segment 3.
    port = int(robot.address.rsplit(":", 1)[1])
    again = SimRobot(robot.objects, port=port)
    try:
        again.arm.ee = robot.arm.ee.copy()
        again.arm.equilibrium = robot.arm.ee.copy()
        resumed = _query(lira, task, again.address)
        assert resumed.exit_code == 0, resumed.stderr
        said = _events(resumed.stdout)
        assert next(e["segment"] for e in said if e["event"] == "goal_sent") == 3
        assert sum(e["event"] == "action" for e in said) == 4
        assert_stacked(again)
    finally:
        again.stop()
    assert load_model(task).progress == []


@pytest.mark.usefixtures("ctrl_c")
def test_ctrl_c_while_moving_holds_the_arm_where_it_is(
    lira: Lira, stacking: Path, tmp_path: Path
) -> None:
    task = copy_task(stacking, tmp_path)
    with sim_robot(speed=0.1) as robot:
        # Once the arm has set off towards segment 1's goal (4 cm from home at 0.1 m/s).
        _when(lambda: robot.arm.goals >= 1 and _from_home(robot) > 0.04, _thread.interrupt_main)
        result = _query(lira, task, robot.address)
        assert eventually(lambda: robot.arm.goals == 2)  # the goal of segment 1, then the hold
        assert robot.arm.goal is not None
        held = robot.arm.goal[:3, 3]
        said = _events(result.stdout)
        first = np.array(next(e["goal"]["position"] for e in said if e["event"] == "goal_sent"))
        # Held on the way: neither at home nor at the goal of segment 1. The pose lira holds is
        # the last it received, seen up to 5 mm (50 ms) behind the arm on a busy machine: 3 cm
        # is a margin of 6x.
        assert np.linalg.norm(held - HOME[:3, 3]) > 0.01
        assert np.linalg.norm(held - first) > 0.01
        assert eventually(lambda: bool(np.linalg.norm(robot.arm.ee[:3, 3] - held) < 0.005))
    assert result.exit_code == 130
    assert [e["event"] for e in said][-2:] == ["hold", "done"]
    assert "stopped after 0 answers" in result.stderr


def test_a_goal_outside_the_workspace_is_never_sent(
    lira: Lira, stacking: Path, tmp_path: Path
) -> None:
    layout = dict(TASKS["stacking"].scenes["scenario_2"])
    far = layout["box_1"].copy()
    far[0, 3] = 0.95  # beyond every demonstrated goal
    layout["box_1"] = far
    task = copy_task(stacking, tmp_path)
    robot = SimRobot(layout)
    try:
        result = _query(lira, task, robot.address)
        assert eventually(lambda: robot.arm.goals == 1)  # only the hold
        assert robot.arm.goal is not None
        assert np.allclose(robot.arm.goal[:3, 3], HOME[:3, 3])
    finally:
        robot.stop()
    assert result.exit_code == 1
    [line] = _error_lines(result.stderr)
    assert "segment 1: the goal 0.950" in line
    assert "outside the workspace" in line
    assert [e["event"] for e in _events(result.stdout)][-3:] == ["hold", "error", "done"]


def test_a_frame_that_never_publishes_is_named_after_the_wait(
    lira: Lira, stacking: Path, tmp_path: Path
) -> None:
    layout = dict(TASKS["stacking"].scenes["scenario_2"])
    del layout["box_3"]
    robot = SimRobot(layout)
    try:
        # Advertised, as a bridge does for a topic with a publisher, but never published.
        silent = foxglove.Channel("/vrpn_mocap/box_3/pose", context=robot.context)
        result = lira("query", stacking, "--scene", robot.address, "--wait", "1", "--dry-run")
        silent.close()
    finally:
        robot.stop()
    assert result.exit_code == 1
    [line] = _error_lines(result.stderr)
    assert "no pose within 1 s for frames box_3 (/vrpn_mocap/box_3/pose: no message yet)" in line
    assert "--wait" in line


def test_an_undecodable_frame_topic_is_one_line(lira: Lira, stacking: Path) -> None:
    layout = dict(TASKS["stacking"].scenes["scenario_2"])
    del layout["box_3"]
    robot = SimRobot(layout)
    try:
        schema = foxglove.Schema(name="mocap_msgs/msg/RigidBody", encoding="ros2msg", data=b"!!")
        broken = foxglove.Channel(
            "/vrpn_mocap/box_3/pose", schema=schema, message_encoding="cdr", context=robot.context
        )
        result = lira("query", stacking, "--scene", robot.address, "--wait", "1", "--dry-run")
        broken.close()
    finally:
        robot.stop()
    assert result.exit_code == 1
    [line] = _error_lines(result.stderr)
    assert "topic /vrpn_mocap/box_3/pose (mocap_msgs/msg/RigidBody, cdr) cannot be decoded" in line


def test_a_robot_without_execute_publishes_nothing(lira: Lira, stacking: Path) -> None:
    with sim_robot() as robot:
        result = lira("query", stacking, "--scene", robot.address, "--robot", robot.address)
        assert robot.arm.goals == 0
    assert result.exit_code == 2
    assert "add --execute" in result.stderr


def test_a_robot_that_does_not_get_there_or_does_not_grip_times_out(
    lira: Lira, stacking: Path, tmp_path: Path
) -> None:
    task = copy_task(stacking, tmp_path)
    with sim_robot(speed=0.001) as robot:
        result = _query(lira, task, robot.address, "--motion-timeout", "1")
    assert result.exit_code == 1
    [line] = _error_lines(result.stderr)
    assert "segment 1: the robot did not reach the goal within 1 s (--motion-timeout)" in line
    assert [e["event"] for e in _events(result.stdout)][-3:] == ["hold", "error", "done"]
    with sim_robot() as robot:
        robot._act = lambda action: None  # type: ignore[method-assign]  # a gripper that ignores lira
        result = _query(lira, task, robot.address, "--event-timeout", "1")
    assert result.exit_code == 1
    [line] = _error_lines(result.stderr)
    assert "segment 1: no grasp seen on /joint_states within 1 s" in line


def test_sigterm_while_moving_stops_as_ctrl_c_does_but_exits_143(
    stacking: Path, tmp_path: Path
) -> None:
    task = copy_task(stacking, tmp_path)
    with sim_robot(speed=0.1) as robot:
        process = subprocess.Popen(
            [sys.executable, "-m", "lira_cli", "query", str(task), "--scene", robot.address,
             "--robot", robot.address, "--execute", "--protocol", "jsonl"],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        )  # fmt: skip
        assert eventually(lambda: robot.arm.goals >= 1 and _from_home(robot) > 0.01)  # on the way
        process.send_signal(signal.SIGTERM)
        stdout, stderr = process.communicate(timeout=30)
        assert eventually(lambda: robot.arm.goals == 2)  # segment 1's goal, then the hold
        goal = robot.arm.goal
        assert goal is not None
        assert eventually(lambda: bool(np.linalg.norm(robot.arm.ee[:3, 3] - goal[:3, 3]) < 0.005))
    assert process.returncode == 143, stderr  # 128 + SIGTERM, not Ctrl-C's 130
    assert [e["event"] for e in _events(stdout)][-2:] == ["hold", "done"]
    assert "stopped after 0 answers" in stderr
    assert "Traceback" not in stderr


def test_the_scene_from_one_bridge_and_the_robot_behind_another(
    lira: Lira, stacking: Path, tmp_path: Path
) -> None:
    task = copy_task(stacking, tmp_path)
    [(questions, answers)] = file_answers(stacking, "label", ("scenario_4",))
    stdin = "".join(json.dumps(a) + "\n" for a in answers)
    with sim_robot("scenario_4", speed=0.6) as robot, old_bridge(robot.address) as relay:
        result = lira(
            "query", task, "--scene", robot.address, "--robot", relay, "--execute",
            "--protocol", "jsonl", stdin=stdin,
        )  # fmt: skip
        assert result.exit_code == 0, result.stderr
        assert_stacked(robot)
    said = _events(result.stdout)
    assert said[-1] == {"event": "done", "questions": questions, "written": str(task)}
    assert sum(e["event"] == "gripper" for e in said) == 6


def test_live_flags_that_cannot_work_are_usage_errors(lira: Lira, stacking: Path) -> None:
    scene = Path(__file__).parents[2] / "sample_data" / "stacking" / "scenes" / "scenario_2.json"
    cases = {
        (
            "--scene",
            str(scene),
            "--robot",
            "ws://127.0.0.1:9",
            "--execute",
        ): "give --scene ws://HOST:PORT",
        (
            "--scene",
            "ws://127.0.0.1:9",
            "--robot",
            "robot:9",
            "--execute",
        ): "give the robot's Foxglove bridge as ws://HOST:PORT",
        ("--scene", "ws://127.0.0.1:9", "--push-time", "-1"): "--push-time must be greater than 0",
    }
    for flags, said in cases.items():
        result = lira("query", stacking, *flags)
        assert result.exit_code == 2, flags
        assert said in result.stderr
    result = lira("query", stacking, "--scene", "ws://127.0.0.1:9", "--wait", "1")
    assert result.exit_code == 1
    [line] = _error_lines(result.stderr)
    assert line.startswith("lira: error: ws://127.0.0.1:9: cannot connect (")
    assert line.endswith("is foxglove_bridge (or lira's simulated robot) running there?")


def test_a_live_scene_alone_is_queried_as_a_file_and_moves_nothing(
    lira: Lira, stacking: Path, tmp_path: Path
) -> None:
    [(questions, answers)] = file_answers(stacking, "label", ("scenario_2",), rules=True)
    stdin = "".join(json.dumps(a) + "\n" for a in answers)
    plan = tmp_path / "plan.json"
    with sim_robot("scenario_2") as robot:
        result = lira(
            "query", stacking, "--scene", robot.address, "--protocol", "jsonl", "--dry-run",
            "--plan", plan, stdin=stdin,
        )  # fmt: skip
        assert robot.arm.goals == 0
        assert robot.arm.actions == []
    assert result.exit_code == 0, result.stderr
    said = _events(result.stdout)
    assert said[-1] == {"event": "done", "questions": questions, "written": None}
    assert not any(e["event"] in ("goal_sent", "hold") for e in said)
    written = json.loads(plan.read_text())
    assert written["scene"] == robot.address
    assert [s["frames"][0] for s in written["segments"]][1::2] == [["box_2"], ["box_4"], ["box_6"]]


def test_a_robot_without_the_tasks_gripper_topic_is_one_line_before_anything_moves(
    lira: Lira, stacking: Path, tmp_path: Path
) -> None:
    task = copy_task(stacking, tmp_path)
    with sim_robot() as robot:
        publish = robot.publish
        robot.publish = lambda topic, fields: (  # type: ignore[method-assign]
            None if topic == "/joint_states" else publish(topic, fields)
        )
        robot.channels["/joint_states"][0].close()  # unadvertised: no gripper on this bridge
        result = _query(lira, task, robot.address)
        assert robot.arm.goals == 0
    assert result.exit_code == 1
    [line] = _error_lines(result.stderr)
    assert line.endswith(
        "the server does not advertise the gripper topic /joint_states of the task"
    )
