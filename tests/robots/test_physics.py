"""The physical Panda: franka_ros's Cartesian impedance law in MuJoCo, felt as a teacher feels it.

A spring of the stiffness set: a hand's steady 10 N moves the end-effector F/K (2.5 cm at
400 N/m) and the controller takes it back when the hand lets go; a new equilibrium is
approached through the controller's filter, never jumped to; the external force estimate
reads the hand's force, plus its bias."""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np
import pytest

from lira_cli.geometry.transforms import transforms_from_pq
from lira_cli.sim.tasks import TASKS

pytest.importorskip("mujoco", reason="the physical robot needs mujoco (pip install lira-cli[sim])")

from lira_cli.robots.physics.impedance import Gains
from lira_cli.robots.physics.robot import PhysicalPanda

SCENE = TASKS["stacking"].scenes["scenario_2"]


@pytest.mark.parametrize("stiffness", [200.0, 400.0, 600.0])
def test_a_hands_steady_force_moves_the_arm_force_over_stiffness_and_it_springs_back(
    stiffness: float,
) -> None:
    arm = PhysicalPanda(SCENE, Gains(translational=stiffness))
    arm.run(0.5)
    start, _ = arm.ee_pose()
    arm.wrench[:3] = [0.0, 10.0, 0.0]
    arm.run(0.1)
    early, _ = arm.ee_pose()
    arm.run(2.9)
    pushed, _ = arm.ee_pose()
    moved = pushed - start
    assert moved[1] == pytest.approx(10.0 / stiffness, rel=0.05)
    assert abs(moved[0]) < 1e-3 and abs(moved[2]) < 1e-3  # noqa: PT018
    assert 0.0 < early[1] - start[1] < moved[1]  # a spring with mass: not there at once
    arm.wrench[:] = 0.0
    arm.run(3.0)
    back, _ = arm.ee_pose()
    assert np.linalg.norm(back - start) < 5e-4


def test_a_new_equilibrium_is_approached_through_the_filter_and_reached() -> None:
    arm = PhysicalPanda(SCENE)
    start, orientation = arm.ee_pose()
    goal = start + np.array([0.1, -0.05, -0.1])
    arm.set_equilibrium(goal, orientation)
    arm.run(0.05)
    soon, _ = arm.ee_pose()
    assert np.linalg.norm(soon - start) < 0.03  # filtered: 50 ms in, only part of the way
    arm.run(2.95)
    reached, held = arm.ee_pose()
    assert np.linalg.norm(reached - goal) < 1e-3
    assert abs(float(held @ orientation)) == pytest.approx(1.0, abs=1e-4)


def test_the_torque_rate_is_limited_as_franka_ros_limits_it() -> None:
    arm = PhysicalPanda(SCENE)
    start, orientation = arm.ee_pose()
    arm.set_equilibrium(start + np.array([0.3, 0.0, 0.0]), orientation)
    last = arm.controller.tau_last.copy()
    for _ in range(200):
        arm.step()
        assert np.max(np.abs(arm.controller.tau_last - last)) <= 1.0 + 1e-9
        last = arm.controller.tau_last.copy()


def test_the_external_force_estimate_is_the_hands_force_with_its_bias() -> None:
    bias = np.array([0.5, -0.3, 1.2])
    arm = PhysicalPanda(SCENE, force_bias=bias)
    assert np.allclose(arm.external_force(), bias)
    arm.wrench[:3] = [-8.0, 0.0, 4.0]
    arm.run(1.0)
    assert np.allclose(arm.external_force(), bias + np.array([-8.0, 0.0, 4.0]), atol=1e-3)


def test_the_boxes_rest_on_the_table_where_the_scene_puts_them() -> None:
    arm = PhysicalPanda(SCENE)
    arm.run(1.0)
    for name, pose in SCENE.items():
        assert np.linalg.norm(arm.object_pose(name)[:3, 3] - pose[:3, 3]) < 1e-3


def _grasped_and_lifted(arm: PhysicalPanda, force: float) -> tuple[np.ndarray, np.ndarray]:
    """Box 2 taken from above with ``force`` and lifted 15 cm: the hand's orientation, and
    where the box stood. Asserts it is held (the fingers 5 cm apart)."""
    _, down = arm.ee_pose()
    box = arm.object_pose("box_2")[:3, 3]
    arm.set_equilibrium(box + np.array([0.0, 0.0, 0.1]), down)
    arm.run(2.5)
    arm.set_equilibrium(box + np.array([0.0, 0.0, -0.02]), down)
    arm.run(2.0)
    arm.grasp(force)
    arm.run(0.8)
    assert 0.045 < arm.width < 0.052  # holding 5 cm
    arm.set_equilibrium(box + np.array([0.0, 0.0, 0.15]), down)
    arm.run(2.5)
    return down, box


def test_a_grasp_holds_a_box_by_friction_and_carries_it() -> None:
    arm = PhysicalPanda(SCENE)
    _, box = _grasped_and_lifted(arm, 30.0)
    lifted = arm.object_pose("box_2")[:3, 3]
    assert lifted[2] - box[2] > 0.12
    arm.move(0.08)
    arm.run(1.5)
    assert arm.object_pose("box_2")[:3, 3][2] < lifted[2] - 0.05  # let go: it falls


def test_a_box_held_stays_in_the_fingers_as_the_arm_crosses_the_table_at_speed() -> None:
    # lira sends each goal (and each waypoint of an approach) as a new equilibrium at once:
    # the arm crosses 45 cm at up to 1 m/s. A 0.1 kg box held with 20 N must stay where the
    # fingers took it: 4 mm along the pads, and box 5 set down on a stand 1 cm off, with the
    # contacts of the boxes as soft as MuJoCo's default (a 0.02 s time constant).
    arm = PhysicalPanda(SCENE)
    down, box = _grasped_and_lifted(arm, 20.0)

    def in_hand() -> np.ndarray:
        position, orientation = arm.ee_pose()
        hand = transforms_from_pq(position[np.newaxis], orientation[np.newaxis])[0]
        return np.linalg.inv(hand) @ arm.object_pose("box_2")[:, 3]

    before, fastest = in_hand(), 0.0
    arm.set_equilibrium(box + np.array([-0.15, 0.4, 0.15]), down)
    for _ in range(300):
        was = arm.ee_pose()[0]
        arm.run(0.01)
        fastest = max(fastest, float(np.linalg.norm(arm.ee_pose()[0] - was)) / 0.01)
    assert fastest > 0.8  # m/s: the crossing is taken at speed
    assert np.linalg.norm(in_hand() - before) < 0.0025


def test_the_franka_state_of_the_physical_robot_has_its_joints_and_torques() -> None:
    from lira_cli.robots.physics.arm import PhysicalArm
    from lira_cli.sim.tasks import HOME

    arm = PhysicalArm(SCENE, HOME)
    arm.panda.wrench[:3] = [0.0, 0.0, -10.0]
    arm.run(1.0)
    joints = arm.joints()
    assert np.allclose(joints["q"], arm.panda.q)
    assert all(len(v) == 7 for v in joints.values())
    expected = np.array(joints["tau_J_d"]) + np.asarray(arm.panda.data.qfrc_gravcomp[:7])
    assert np.allclose(np.array(joints["tau_J"]) - expected, joints["tau_ext_hat_filtered"])
    # the hand's 10 N down at the hand, seen at the joints (J^T F)
    assert np.allclose(
        joints["tau_ext_hat_filtered"], arm.panda.jacobian()[:3].T @ [0, 0, -10.0], atol=0.05
    )


def test_a_picture_of_the_arm_the_boxes_and_the_goal_is_a_png(tmp_path: Path) -> None:
    from lira_cli.robots.physics.picture import HEIGHT, WIDTH, render

    arm = PhysicalPanda(SCENE)
    out = tmp_path / "robot.png"
    render(arm, out, goal=np.array([0.4, -0.2, 0.08]), corrected=[np.array([0.55, 0.2, 0.08])])
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = struct.unpack(">II", data[16:24])
    assert (width, height) == (WIDTH, HEIGHT)
    pixels = (
        np.frombuffer(
            zlib.decompress(data[data.index(b"IDAT") + 4 : data.index(b"IEND") - 8]), np.uint8
        )
        .reshape(HEIGHT, WIDTH * 3 + 1)[:, 1:]
        .reshape(HEIGHT, WIDTH, 3)
    )
    # The goal's green and the corrected goal's red are in the picture; so is the table.
    assert ((pixels[..., 1] > 150) & (pixels[..., 0] < 100)).sum() > 20
    assert ((pixels[..., 0] > 150) & (pixels[..., 1] < 60) & (pixels[..., 2] < 60)).sum() > 20
    assert not list(tmp_path.glob(".*partial"))


def test_foxglove_draws_the_physical_arm_the_boxes_and_the_goal_where_the_physics_has_them() -> (
    None
):
    from websockets.sync.client import connect
    from websockets.typing import Subprotocol

    from lira_cli.robots.physics.scene import TOPIC
    from lira_cli.robots.robot import SimRobot
    from tests.foxglove_ws import next_message, subscribe

    robot = SimRobot(SCENE, physics=True, realtime=False)
    try:
        protocols = [Subprotocol("foxglove.sdk.v1"), Subprotocol("foxglove.websocket.v1")]
        with connect(robot.address, subprotocols=protocols) as ws:
            cls = subscribe(ws, {}, TOPIC, 3)
            robot.arm.goal = robot.arm.ee.copy()  # as if lira had sent where the arm is
            robot.arm.goal[:3, 3] += [0.0, 0.1, 0.0]
            robot.run_for(0.3)
            update = next_message(ws, cls, 3)
    finally:
        robot.stop()
    entities = {e["id"]: e for e in update["entities"]}
    assert {e["frameId"] for e in entities.values()} == {"panda_link0"}
    arm = entities["robot"]
    cubes = [
        (np.array([c["pose"]["position"].get(k, 0.0) for k in "xyz"]), c) for c in arm["cubes"]
    ]
    # Every box is a 5 cm cube, its centre half a box under the frame the mocap reports.
    for name, frame in robot.objects.items():
        centre = frame[:3, 3] - frame[:3, 2] * 0.025
        near = [c for at, c in cubes if np.linalg.norm(at - centre) < 1e-3]
        assert len(near) == 1, name
        assert [near[0]["size"][k] for k in "xyz"] == pytest.approx([0.05] * 3)
    # The finger pads are at the end-effector, the links (cylinders) run from the base up.
    tcp = robot.arm.ee[:3, 3]
    assert sum(np.linalg.norm(at - tcp) < 0.06 for at, _ in cubes) == 2
    assert len(arm["cylinders"]) >= 7
    # lira's goal, a green ball.
    (ball,) = entities["goal"]["spheres"]
    at = np.array([ball["pose"]["position"].get(k, 0.0) for k in "xyz"])
    assert at == pytest.approx(robot.arm.goal[:3, 3])
    assert ball["color"]["g"] > 0.5
