"""``lira topics``: the survey of a recording, which role each topic and frame would play."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.support import Lira, one_box_demo


def test_topics_json_lists_roles_counts_and_frames(tmp_path: Path, lira: Lira) -> None:
    bag = one_box_demo(tmp_path / "demo.bag")

    report = lira.json("topics", bag)["recordings"][0]

    assert report["format"] == "ROS1 bag"
    roles = report["roles"]
    assert roles["ee"] == "/franka_state_controller/franka_states"
    assert roles["base"] == "panda_link0"
    assert roles["frames"] == {
        "box": "/vrpn_client_node/box/pose",
        "target": "/vrpn_client_node/target/pose",
    }
    topics = {t["topic"]: t for t in report["topics"]}
    assert topics["/franka_state_controller/franka_states"]["rate"] == pytest.approx(30.0, abs=0.5)
    assert topics["/franka_gripper/joint_states"]["role"].startswith(
        "gripper (panda_finger_joint1+panda_finger_joint2"
    )
    assert topics["/vrpn_client_node/box/pose"]["role"] == "frame box"
    frames = {f["frame"]: f for f in report["tf_frames"]}
    assert frames["panda_link0"]["parent"] == "world"
    assert frames["panda_link0"]["static"] is True
    assert report["problems"] == []


def test_topics_table_names_every_role(tmp_path: Path, lira: Lira) -> None:
    mcap = one_box_demo(tmp_path / "demo.mcap", "ros2_tf", "mcap")

    result = lira("topics", mcap)

    assert result.exit_code == 0
    out = result.stdout
    assert "end-effector" in out
    assert "panda_hand_tcp" in out
    assert "gripper (panda_finger_joint1+panda_finger_joint2)" in out
    assert "frame box" in out
    assert "robot" in out
    assert "base (a candidate)" in out
