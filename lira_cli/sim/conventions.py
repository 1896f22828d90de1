"""How real robot setups publish what the simulator computes: topics, rates, frames.

Two conventions, each giving a list of ``(topic, msgtype, time_ns, fields)``:

- :func:`franka_ros1`: franka_ros on ROS1: ``FrankaState`` at 30 Hz,
  ``/franka_gripper/joint_states``, ``/joint_states`` (arm and fingers),
  motion-capture ``PoseStamped`` topics in a ``world`` frame and a static
  ``world -> panda_link0`` on ``/tf_static``.
- :func:`ros2_tf`: a ROS2 arm whose links (and TCP) are on ``/tf``, fingers
  in ``/joint_states``; objects from motion capture (as TF frames under
  ``world`` or as ``/vrpn_mocap/NAME/pose`` topics) or from AprilTags under a
  camera fixed to the base.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np

from ..geometry.transforms import FloatArray, invert_transforms, pq_from_transforms
from .motion import SIM_RATE, Timeline, pose, translate

Msg = tuple[str, str, int, dict[str, Any]]

#: Link8 (flange) to hand, and hand to TCP, as on a Franka hand.
HAND_IN_FLANGE = pose(0.0, 0.0, 0.0, -np.pi / 4)
TCP_IN_HAND = translate((0.0, 0.0, 0.1034))
#: Where the robot base stands in the motion-capture world.
BASE_IN_WORLD = pose(0.6, -0.4, 0.0, np.pi / 2)
#: A camera looking down at the table from above the base.
CAMERA_IN_BASE = pose(0.45, 0.0, 0.9, np.pi)
OPTICAL_IN_CAMERA = pose(0.0, 0.0, 0.0, -np.pi / 2, down=True)


def _ns(t: float) -> int:
    return round(t * 1e9)


def _stamp(t: float) -> dict[str, int]:
    ns = _ns(t)
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


def header(t: float, frame_id: str) -> dict[str, Any]:
    """A ``std_msgs/Header`` (as fields) stamped ``t`` (epoch s)."""
    return {"stamp": _stamp(t), "frame_id": frame_id}


def pq_fields(p: FloatArray, q: FloatArray) -> dict[str, Any]:
    """A ``geometry_msgs/Pose`` (as fields) at ``p``, turned by the quaternion ``q`` (xyzw)."""
    return {
        "position": dict(zip("xyz", map(float, p), strict=True)),
        "orientation": dict(zip("xyzw", map(float, q), strict=True)),
    }


def _pose_fields(transform: FloatArray) -> dict[str, Any]:
    p, q = pq_from_transforms(transform[np.newaxis])
    return pq_fields(p[0], q[0])


def transform_fields(t: float, parent: str, child: str, transform: FloatArray) -> dict[str, Any]:
    """A ``geometry_msgs/TransformStamped`` (as fields) of ``child`` in ``parent`` at ``t``."""
    fields = _pose_fields(transform)
    return {
        "header": header(t, parent),
        "child_frame_id": child,
        "transform": {"translation": fields["position"], "rotation": fields["orientation"]},
    }


def _ticks(timeline: Timeline, rate: float, phase: float = 0.0) -> FloatArray:
    """Indices of the timeline sampled at ``rate`` Hz."""
    step = SIM_RATE / rate
    idx = np.arange(phase * step, len(timeline.times), step)
    return np.unique(np.round(idx).astype(int).clip(0, len(timeline.times) - 1))


def _joint_angles(t: float) -> list[float]:
    # Any smooth motion will do: these only fill the arm's joint states and link frames.
    return [0.3 * np.sin(0.2 * t + i) for i in range(7)]


def arm_links(ee2base: FloatArray, t: float, arm: str) -> list[tuple[str, str, FloatArray]]:
    """Link frames ``arm_link0 .. arm_link8`` whose chain ends at the flange of ``ee2base``."""
    flange = ee2base @ invert_transforms((HAND_IN_FLANGE @ TCP_IN_HAND)[np.newaxis])[0]
    edges = []
    link2base = np.eye(4)
    for i, q in enumerate(_joint_angles(t), start=1):
        edge = pose(0.0, 0.0, 0.1, q)
        edges.append((f"{arm}_link{i - 1}", f"{arm}_link{i}", edge))
        link2base = link2base @ edge
    edges.append(
        (f"{arm}_link7", f"{arm}_link8", invert_transforms(link2base[np.newaxis])[0] @ flange)
    )
    return edges


def _joint_state(t: float, arm: str, width: float, with_arm: bool) -> dict[str, Any]:
    names, positions = [], []
    if with_arm:
        names += [f"{arm}_joint{i}" for i in range(1, 8)]
        positions += _joint_angles(t)
    names += [f"{arm}_finger_joint1", f"{arm}_finger_joint2"]
    positions += [width / 2, width / 2]
    return {
        "header": header(t, ""),
        "name": names,
        "position": positions,
        "velocity": [0.0] * len(names),
        "effort": [0.0] * len(names),
    }


def franka_ros1(
    timeline: Timeline, state_rate: float = 30.0, mocap_rate: float = 100.0
) -> list[Msg]:
    """Messages of a franka_ros (ROS1) setup with a motion-capture system."""
    msgs: list[Msg] = []
    t0 = float(timeline.times[0])
    msgs.append(
        (
            "/tf_static",
            "tf2_msgs/TFMessage",
            _ns(t0),
            {"transforms": [transform_fields(t0, "world", "panda_link0", BASE_IN_WORLD)]},
        )
    )
    for i in _ticks(timeline, state_rate):
        t = float(timeline.times[i])
        o_t_ee = timeline.ee2base[i].T.reshape(-1)  # column-major, as libfranka stores it
        msgs.append(
            (
                "/franka_state_controller/franka_states",
                "franka_msgs/FrankaState",
                _ns(t),
                {
                    "header": header(t, ""),
                    "q": _joint_angles(t)
                    if timeline.joints is None
                    else timeline.joints[i].tolist(),
                    "O_T_EE": o_t_ee.tolist(),
                    "O_T_EE_d": o_t_ee.tolist(),
                    "F_T_EE": (HAND_IN_FLANGE @ TCP_IN_HAND).T.reshape(-1).tolist(),
                    "EE_T_K": np.eye(4).reshape(-1).tolist(),
                    "time": t - t0,
                    "control_command_success_rate": 1.0,
                    "robot_mode": 3,
                },
            )
        )
        width = float(timeline.width[i])
        msgs.append(
            (
                "/franka_gripper/joint_states",
                "sensor_msgs/JointState",
                _ns(t),
                _joint_state(t, "panda", width, False),
            )
        )
        msgs.append(
            (
                "/joint_states",
                "sensor_msgs/JointState",
                _ns(t) + 1000,
                _joint_state(t, "panda", width, True),
            )
        )
    for i in _ticks(timeline, mocap_rate, phase=0.3):
        t = float(timeline.times[i])
        for name, poses in timeline.objects.items():
            msgs.append(
                (
                    f"/vrpn_client_node/{name}/pose",
                    "geometry_msgs/PoseStamped",
                    _ns(t),
                    {"header": header(t, "world"), "pose": _pose_fields(BASE_IN_WORLD @ poses[i])},
                )
            )
    return sorted(msgs, key=lambda m: m[2])


ObjectSource = Literal["tf_world", "mocap_topics", "apriltag"]


def ros2_tf(
    timeline: Timeline,
    *,
    arm: str = "panda",
    objects: ObjectSource = "tf_world",
    tf_rate: float = 30.0,
    object_rate: float = 30.0,
) -> list[Msg]:
    """Messages of a ROS2 setup: robot links and TCP on /tf, fingers in /joint_states."""
    msgs: list[Msg] = []
    t0 = float(timeline.times[0])
    base = f"{arm}_link0"
    statics = [
        transform_fields(t0, f"{arm}_link8", f"{arm}_hand", HAND_IN_FLANGE),
        transform_fields(t0, f"{arm}_hand", f"{arm}_hand_tcp", TCP_IN_HAND),
    ]
    if objects != "apriltag":
        statics.append(transform_fields(t0, "world", base, BASE_IN_WORLD))
    else:
        statics.append(transform_fields(t0, base, "camera_link", CAMERA_IN_BASE))
        statics.append(
            transform_fields(t0, "camera_link", "camera_color_optical_frame", OPTICAL_IN_CAMERA)
        )
    msgs.append(("/tf_static", "tf2_msgs/TFMessage", _ns(t0), {"transforms": statics}))
    for i in _ticks(timeline, tf_rate):
        t = float(timeline.times[i])
        width = float(timeline.width[i])
        transforms = [
            transform_fields(t, p, c, e) for p, c, e in arm_links(timeline.ee2base[i], t, arm)
        ]
        for side, sign in (("left", 1.0), ("right", -1.0)):
            finger = pose(0.0, sign * width / 2, 0.0584, 0.0 if sign > 0 else np.pi)
            transforms.append(transform_fields(t, f"{arm}_hand", f"{arm}_{side}finger", finger))
        msgs.append(("/tf", "tf2_msgs/TFMessage", _ns(t), {"transforms": transforms}))
        msgs.append(
            (
                "/joint_states",
                "sensor_msgs/JointState",
                _ns(t) + 1000,
                _joint_state(t, arm, width, True),
            )
        )
    camera2base = CAMERA_IN_BASE @ OPTICAL_IN_CAMERA
    base2camera = invert_transforms(camera2base[np.newaxis])[0]
    for i in _ticks(timeline, object_rate, phase=0.5):
        t = float(timeline.times[i])
        if objects == "mocap_topics":
            for name, poses in timeline.objects.items():
                msgs.append(
                    (
                        f"/vrpn_mocap/{name}/pose",
                        "geometry_msgs/PoseStamped",
                        _ns(t),
                        {
                            "header": header(t, "world"),
                            "pose": _pose_fields(BASE_IN_WORLD @ poses[i]),
                        },
                    )
                )
            continue
        if objects == "tf_world":
            items = [
                transform_fields(t, "world", n, BASE_IN_WORLD @ p[i])
                for n, p in timeline.objects.items()
            ]
        else:
            items = [
                transform_fields(t, "camera_color_optical_frame", n, base2camera @ p[i])
                for n, p in timeline.objects.items()
            ]
        msgs.append(("/tf", "tf2_msgs/TFMessage", _ns(t) + 2000, {"transforms": items}))
    return sorted(msgs, key=lambda m: m[2])
