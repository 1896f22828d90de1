"""The simulated robot: a person's keyboard hand, its command line, and decoding ros2idl schemas."""

from __future__ import annotations

import subprocess
import sys
import time
from typing import Any

import foxglove
import numpy as np
import pytest
from rosbags.typesys import Stores, get_types_from_idl, get_typestore

from lira_cli.live.client import FoxgloveClient
from lira_cli.robots.hands import KeyboardTeacher
from lira_cli.sim.tasks import HOME
from tests.live.servers import eventually, sdk_server, sent_until, sim_robot

IDL = """module lab_msgs {
  module msg {
    struct Point3 {
      double x;
      double y;
      double z;
    };
  };
};
"""


def test_a_typed_push_and_move_act_on_the_simulated_arm() -> None:
    teacher = KeyboardTeacher()
    with sim_robot(teacher=teacher, realtime=False) as robot:  # stepped in simulated time
        assert teacher.command("push +y").startswith("pushing towards")
        robot.run_for(0.4)
        assert robot.arm.ee[1, 3] - HOME[1, 3] > 0.02  # pressed 3 cm towards +y
        robot.run_for(0.8)
        assert np.allclose(robot.arm.ee[:3, 3], HOME[:3, 3])  # let go: back where it was held
        assert "moving the arm" in teacher.command("move 0.4 0.1 0.3")
        robot.run_for(3.0)  # 0.27 m at the hand's 0.2 m/s
        assert np.allclose(robot.arm.ee[:3, 3], [0.4, 0.1, 0.3], atol=1e-6)
        assert teacher.command("let go") == "let go"
        assert "type push" in teacher.command("jump")


def _said(stdout: Any) -> str:
    """The robot's next line, past its pace reports (``simulated robot: 1.00x real time``)."""
    while (line := stdout.readline()).startswith("simulated robot: "):
        pass
    return str(line)


class _SlowHand(KeyboardTeacher):
    """A hand that takes 30 ms a control period of 10 ms to think."""

    def touch(self, *args: Any) -> Any:
        time.sleep(0.03)
        return super().touch(*args)


def test_a_robot_that_cannot_keep_up_says_its_real_time_factor() -> None:
    with sim_robot(teacher=_SlowHand()) as robot:
        assert eventually(lambda: robot.realtime_factor < 0.5)


def test_the_physical_robot_says_how_fast_it_runs() -> None:
    pytest.importorskip("mujoco", reason="the physical robot needs mujoco (lira-cli[sim])")
    process = subprocess.Popen(
        [sys.executable, "-m", "lira_cli.robots", "--port", "0", "--physics", "--franka"],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert process.stdout is not None
        assert process.stdout.readline().startswith("simulated robot at ws://127.0.0.1:")
        pace = process.stdout.readline()
        assert pace.startswith("simulated robot: ")
        assert pace.endswith("x real time (physics and control at 1 kHz)\n")
    finally:
        process.terminate()
        process.wait(10)


@pytest.mark.parametrize("command", ["lira_cli.robots", "lira_cli.sim.robot"])  # and its old name
def test_the_simulated_robot_runs_from_the_command_line(command: str) -> None:
    process = subprocess.Popen(
        [sys.executable, "-m", command, "--port", "0", "--hands", "keyboard"],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert process.stdout is not None
        assert process.stdin is not None
        first = process.stdout.readline()
        assert first.startswith("simulated robot at ws://127.0.0.1:")
        address = first.split()[3].rstrip(";")
        client = FoxgloveClient(address)
        assert "/vrpn_mocap/box_1/pose" in client.channels or client.wait_for(["/tf"], 3.0) == []
        client.close()
        assert "type push" in _said(process.stdout)
        process.stdin.write("push +x\n")
        process.stdin.flush()
        assert _said(process.stdout).startswith("pushing towards +1.00")
    finally:
        process.terminate()
        process.wait(10)


def test_a_ros2idl_channel_decodes() -> None:
    store = get_typestore(Stores.EMPTY)
    store.register(get_types_from_idl(IDL))
    point = store.types["lab_msgs/msg/Point3"](x=1.0, y=2.0, z=3.0)
    payload = bytes(store.serialize_cdr(point, "lab_msgs/msg/Point3"))
    with sdk_server() as (server, context):
        schema = foxglove.Schema(name="lab_msgs/msg/Point3", encoding="ros2idl", data=IDL.encode())
        channel = foxglove.Channel("/point", schema=schema, message_encoding="cdr", context=context)
        client = FoxgloveClient(f"ws://127.0.0.1:{server.port}")
        assert client.wait_for(["/point"], 3.0) == []
        got: list[tuple[str, object]] = []
        client.subscribe("/point", lambda msgtype, msg, at: got.append((msgtype, msg)))
        assert sent_until(lambda: channel.log(payload), lambda: bool(got))
        client.close()
    msgtype, msg = got[0]
    assert msgtype == "lab_msgs/Point3"
    assert (msg.x, msg.y, msg.z) == (1.0, 2.0, 3.0)  # type: ignore[attr-defined]


def test_the_franka_state_goes_out_at_franka_state_controllers_30_hz() -> None:
    from lira_cli.robots.robot import FRANKA_TOPIC

    # franka_ros publishes FrankaState at its publish_rate (30 Hz), not at the control rate:
    # lira feels pushes and let-go in it at that rate. The TF goes out every period (100 Hz).
    with sim_robot(franka=True, realtime=False) as robot:
        client = FoxgloveClient(robot.address)
        try:
            assert client.wait_for([FRANKA_TOPIC, "/tf"], 3.0) == []
            heard: dict[str, list[float]] = {FRANKA_TOPIC: [], "/tf": []}
            for topic, times in heard.items():

                def hear(_type: str, _msg: Any, at: float, times: list[float] = times) -> None:
                    times.append(at)

                client.subscribe(topic, hear)
            time.sleep(0.5)  # subscribed at the server before the robot steps
            robot.run_for(2.0)
            assert eventually(lambda: len(heard["/tf"]) == 200)
            assert len(heard[FRANKA_TOPIC]) == 60
        finally:
            client.close()
