"""The Foxglove WebSocket client against the Foxglove SDK's own server: the handshake with each
subprotocol name, channels in cdr (ros2msg), ros1 (ros1msg) and json, publishing back."""

from __future__ import annotations

import json
from pathlib import Path

import foxglove
import numpy as np
import pytest

from lira_cli.demo.roles import RoleSpec
from lira_cli.live.client import FoxgloveClient, LiveError
from lira_cli.live.state import LiveState, task_roles
from lira_cli.model import load_model
from lira_cli.robots.robot import ACTION_TOPIC, FRANKA_TOPIC, GOAL_TOPIC
from lira_cli.sim.tasks import TASKS
from tests.live.servers import PATIENCE, eventually, old_bridge, sdk_server, sent_until, sim_robot

SCENE = TASKS["stacking"].scenes["scenario_2"]


def _ee(state: LiveState) -> np.ndarray:
    """The end-effector's latest position."""
    latest = state.ee.latest()
    assert latest is not None
    return latest[:3, 3]


def test_the_sdk_server_takes_the_sdk_subprotocol_offered_alone() -> None:
    with sdk_server() as (server, _):
        client = FoxgloveClient(f"ws://127.0.0.1:{server.port}", subprotocols=("foxglove.sdk.v1",))
        assert client.subprotocol == "foxglove.sdk.v1"
        assert "fg-library" in client.info["metadata"]
        client.close()


def test_the_original_subprotocol_offered_alone_works_with_a_server_that_speaks_it() -> None:
    # The SDK's server (foxglove_bridge 3) refuses foxglove.websocket.v1 alone with HTTP 400;
    # foxglove_bridge 0.8 speaks only that name. The relay is such a server, over the SDK's.
    with sim_robot() as robot, old_bridge(robot.address) as address:
        refused = pytest.raises(LiveError, match=r"refused the WebSocket handshake \(HTTP 400\)")
        with refused:
            FoxgloveClient(robot.address, subprotocols=("foxglove.websocket.v1",))
        client = FoxgloveClient(address, subprotocols=("foxglove.websocket.v1",))
        assert client.subprotocol == "foxglove.websocket.v1"
        assert client.wait_for(["/tf", "/vrpn_mocap/box_1/pose"], 10.0) == []
        client.close()


@pytest.mark.parametrize("ros", [2, 1])
def test_cdr_and_ros1_channels_decode_poses_tf_and_a_franka_state(stacking: Path, ros: int) -> None:
    with sim_robot(ros=ros, franka=True) as robot:
        client = FoxgloveClient(robot.address)
        assert client.wait_for(["/tf", FRANKA_TOPIC], PATIENCE) == []  # advertised after serverInfo
        encoding = "cdr" if ros == 2 else "ros1"
        schema = "ros2msg" if ros == 2 else "ros1msg"
        assert client.supported_encodings == [encoding]
        tf = client.channels["/tf"]
        assert (tf.encoding, tf.schema_encoding, tf.msgtype) == (
            encoding,
            schema,
            "tf2_msgs/TFMessage",
        )
        assert client.channels[FRANKA_TOPIC].msgtype == "franka_msgs/FrankaState"
        spec = RoleSpec(ee=FRANKA_TOPIC)
        state = LiveState(client, task_roles(load_model(stacking), spec), robot=True)
        state.subscribe()
        scene = state.wait_scene(10.0, robot.address)
        for name, pose in SCENE.items():  # mocap in world, brought into the base through /tf_static
            assert np.allclose(scene.frames[name][:3, 3], pose[:3, 3], atol=1e-9)
        assert eventually(lambda: len(state.ee) > 5 and len(state.gripper) > 5)
        assert state.has_force
        assert np.allclose(_ee(state), [0.35, 0.0, 0.45])
        assert state.gripper.latest() == pytest.approx(0.08)
        # Publishing back in the server's encoding, with a client advertise.
        client.advertise(GOAL_TOPIC, "geometry_msgs/PoseStamped")
        client.advertise(ACTION_TOPIC, "std_msgs/String")
        goal = {
            "header": {"frame_id": "panda_link0"},
            "pose": {
                "position": {"x": 0.4, "y": 0.1, "z": 0.3},
                "orientation": {"x": 1.0, "w": 0.0},
            },
        }

        # Sent again until it arrives: the server may still be taking in the advertisement
        # (then the action, advertised with it, is taken in too).
        assert sent_until(
            lambda: client.publish(GOAL_TOPIC, goal),
            lambda: bool(np.allclose(_ee(state), [0.4, 0.1, 0.3], atol=1e-6)),
        )
        assert np.allclose(_ee(state), [0.4, 0.1, 0.3], atol=1e-6)
        client.publish(ACTION_TOPIC, {"data": "grasp"})
        assert eventually(lambda: robot.arm.actions == ["grasp"])
        assert robot.arm.actions == ["grasp"]
        client.close()


def test_a_json_channel_decodes_without_a_schema_and_a_broken_schema_is_one_line() -> None:
    with sdk_server() as (server, context):
        pose = foxglove.Channel("/box/pose", message_encoding="json", context=context)
        broken = foxglove.Channel(
            "/broken",
            schema=foxglove.Schema(
                name="my_msgs/msg/Broken", encoding="ros2msg", data=b"not a := definition"
            ),
            message_encoding="cdr",
            context=context,
        )
        client = FoxgloveClient(f"ws://127.0.0.1:{server.port}")
        assert client.wait_for(["/box/pose", "/broken"], 10.0) == []
        got: list[object] = []
        client.subscribe("/box/pose", lambda msgtype, msg, at: got.append(msg))
        message = {"frame_id": "panda_link0", "pose": {"position": {"x": 1, "y": 2, "z": 3}}}
        assert sent_until(lambda: pose.log(json.dumps(message).encode()), lambda: bool(got))
        assert got[0] == message
        with pytest.raises(
            LiveError, match=r"topic /broken \(my_msgs/msg/Broken, cdr\) cannot be decoded"
        ):
            client.subscribe("/broken", lambda msgtype, msg, at: None)
        with pytest.raises(LiveError, match="does not advertise /nothing"):
            client.subscribe("/nothing", lambda msgtype, msg, at: None)
        client.close()
        broken.close()


def test_no_server_and_a_server_that_goes_away_are_one_line_each() -> None:
    with pytest.raises(LiveError, match=r"ws://127.0.0.1:9: cannot connect .*is foxglove_bridge"):
        FoxgloveClient("ws://127.0.0.1:9", timeout=1.0)
    with sim_robot() as robot:
        client = FoxgloveClient(robot.address)
        robot.server.stop()
        assert eventually(lambda: client.lost is not None)
        with pytest.raises(LiveError, match=r"connection was lost|closed the connection"):
            client.check()
        client.close()


def test_a_server_without_client_publishing_is_refused_before_anything_is_sent() -> None:
    with sdk_server() as (server, _):
        client = FoxgloveClient(f"ws://127.0.0.1:{server.port}")
        with pytest.raises(LiveError, match="no clientPublish capability"):
            client.advertise(GOAL_TOPIC, "geometry_msgs/PoseStamped")
        client.close()
