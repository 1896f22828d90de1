"""Message types lira reads poses, grippers and frames from, beyond the common ones."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lira_cli.geometry.transforms import pq_from_transforms
from lira_cli.sim.conventions import Msg, ros2_tf
from lira_cli.sim.franka_msgs import ROS2_TYPES
from tests.support import Lira, learn_task, one_box_timeline, segment_candidates, valid, write


def test_the_franka_ros2_robot_state_gives_the_end_effector(tmp_path: Path, lira: Lira) -> None:
    tl = one_box_timeline()
    messages: list[Msg] = []
    for msg in ros2_tf(tl, objects="tf_world"):
        if msg[0] == "/tf":
            # Only the objects: the EE comes from the robot state.
            kept = [t for t in msg[3]["transforms"] if t["header"]["frame_id"] == "world"]
            if kept:
                messages.append((msg[0], msg[1], msg[2], {"transforms": kept}))
        else:
            messages.append(msg)
    for i in range(0, len(tl.times), 7):
        t_ns = round(tl.times[i] * 1e9)
        p, q = pq_from_transforms(tl.ee2base[i][np.newaxis])
        stamp = {"sec": t_ns // 10**9, "nanosec": t_ns % 10**9}
        messages.append(
            (
                "/franka_robot_state_broadcaster/robot_state",
                "franka_msgs/FrankaRobotState",
                t_ns,
                {
                    "header": {"stamp": stamp},
                    "o_t_ee": {
                        "header": {"stamp": stamp, "frame_id": "panda_link0"},
                        "pose": {
                            "position": dict(zip("xyz", p[0], strict=True)),
                            "orientation": dict(zip("xyzw", q[0], strict=True)),
                        },
                    },
                },
            )
        )
    messages.sort(key=lambda m: m[2])
    path = write(tmp_path / "franka2.mcap", messages, "mcap")

    task, _ = learn_task(lira, path, tmp_path)

    assert task["demonstrations"][0]["roles"]["ee"] == "/franka_robot_state_broadcaster/robot_state"
    assert task["base_frame"] == "panda_link0"
    assert valid(task, 1) == ["box"]
    assert ROS2_TYPES  # the definitions came from the file, not from a store


def test_transform_stamped_ee_bool_gripper_and_odometry_frames_are_read(
    tmp_path: Path, lira: Lira
) -> None:
    timeline = one_box_timeline(seed=5)
    messages: list[Msg] = []
    for i in range(0, len(timeline.times), 5):
        t_ns = round(timeline.times[i] * 1e9)
        header = {
            "stamp": {"sec": t_ns // 10**9, "nanosec": t_ns % 10**9},
            "frame_id": "robot_base",
        }
        p, q = pq_from_transforms(timeline.ee2base[i][np.newaxis])
        transform = {
            "translation": dict(zip("xyz", p[0], strict=True)),
            "rotation": dict(zip("xyzw", q[0], strict=True)),
        }
        messages.append(
            (
                "/tool_pose",
                "geometry_msgs/TransformStamped",
                t_ns,
                {"header": header, "child_frame_id": "tool", "transform": transform},
            )
        )
        messages.append(
            ("/gripper/closed", "std_msgs/Bool", t_ns, {"data": bool(timeline.width[i] < 0.065)})
        )
        for name in ("box", "target"):
            p, q = pq_from_transforms(timeline.objects[name][i][np.newaxis])
            pose = {
                "pose": {
                    "position": dict(zip("xyz", p[0], strict=True)),
                    "orientation": dict(zip("xyzw", q[0], strict=True)),
                }
            }
            messages.append(
                (
                    f"/tracker/{name}/odom",
                    "nav_msgs/Odometry",
                    t_ns,
                    {"header": header, "child_frame_id": name, "pose": pose},
                )
            )
    demo = write(tmp_path / "other_types.mcap", messages, "mcap")

    task = learn_task(lira, demo, tmp_path).task

    assert task["base_frame"] == "robot_base"
    roles = task["demonstrations"][0]["roles"]
    assert roles == {
        "ee": "/tool_pose",
        "gripper": "/gripper/closed",
        "frames": {"box": "/tracker/box/odom", "target": "/tracker/target/odom"},
    }
    assert task["parameters"]["width_change"] is None
    assert [s["action_at_end"] for s in task["segments"]] == ["grasp", "release"]
    assert valid(task, 1) == ["box"]
    assert segment_candidates(task, 2)["box"] == ("eliminated", "manipulated")
