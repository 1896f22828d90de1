"""What lira understands of ROS (and Foxglove JSON) messages, turned into arrays.

Decoded messages are objects with ROS field names as attributes (rosbags) or
dicts (JSON channels). The accumulators here take them one at a time and
hand back numpy arrays; no message object leaves this module.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from ..geometry.transforms import FloatArray

#: Message types carrying one pose per message.
POSE_TYPES = frozenset(
    {
        "geometry_msgs/PoseStamped",
        "geometry_msgs/TransformStamped",
        "geometry_msgs/PoseWithCovarianceStamped",
        "nav_msgs/Odometry",
        "franka_msgs/FrankaState",
        "franka_msgs/FrankaRobotState",
        "foxglove.PoseInFrame",
    }
)
#: Robot state messages: an end-effector pose in the arm's base (``O``) frame.
ROBOT_STATE_TYPES = frozenset({"franka_msgs/FrankaState", "franka_msgs/FrankaRobotState"})
TF_TYPES = frozenset(
    {"tf2_msgs/TFMessage", "tf/tfMessage", "foxglove.FrameTransform", "foxglove.FrameTransforms"}
)
JOINT_STATE_TYPE = "sensor_msgs/JointState"
WIDTH_TYPES = frozenset({"std_msgs/Float32", "std_msgs/Float64"})
BOOL_TYPES = frozenset({"std_msgs/Bool"})


def _get(msg: Any, name: str) -> Any:
    if isinstance(msg, dict):
        return msg.get(name)
    return getattr(msg, name, None)


def stamp_seconds(stamp: Any) -> float:
    """Seconds of a ROS1/ROS2/Foxglove time (``sec``/``secs`` + ``nanosec``/``nsec``/``nsecs``)."""
    if stamp is None:
        return 0.0
    if isinstance(stamp, (int, float)):
        return float(stamp)
    sec = _get(stamp, "sec")
    if sec is None:
        sec = _get(stamp, "secs")
    nsec = _get(stamp, "nanosec")
    if nsec is None:
        nsec = _get(stamp, "nsec")
    if nsec is None:
        nsec = _get(stamp, "nsecs")
    return float(sec or 0) + float(nsec or 0) * 1e-9


def _xyz(vec: Any) -> tuple[float, float, float]:
    return (
        float(_get(vec, "x") or 0.0),
        float(_get(vec, "y") or 0.0),
        float(_get(vec, "z") or 0.0),
    )


def _xyzw(quat: Any) -> tuple[float, float, float, float]:
    w = _get(quat, "w")
    return (*_xyz(quat), float(1.0 if w is None else w))


def _header(msg: Any) -> tuple[float, str]:
    header = _get(msg, "header")
    if header is None:
        return stamp_seconds(_get(msg, "timestamp")), str(_get(msg, "frame_id") or "")
    return stamp_seconds(_get(header, "stamp")), str(_get(header, "frame_id") or "")


def pose_child_frame_id(msgtype: str, msg: Any) -> str:
    """The frame a pose message describes, where the message names it."""
    if msgtype in ("geometry_msgs/TransformStamped", "nav_msgs/Odometry"):
        return str(_get(msg, "child_frame_id") or "")
    return ""


@dataclass
class PoseAccumulator:
    """Collects the poses of one topic.

    Attributes:
        msgtype: The topic's type (one of :data:`POSE_TYPES`).
    """

    msgtype: str
    stamps: list[float] = field(default_factory=list)
    log_times: list[float] = field(default_factory=list)
    values: list[Any] = field(default_factory=list)
    frame_ids: set[str] = field(default_factory=set)

    def add(self, msg: Any, log_time: float) -> None:
        """Take one message."""
        kind = self.msgtype
        stamp, frame_id = _header(msg)
        if kind == "franka_msgs/FrankaState":
            # O_T_EE is a 4x4 matrix stored column-major.
            value: Any = np.asarray(_get(msg, "O_T_EE"), dtype=np.float64)
        elif kind == "franka_msgs/FrankaRobotState":
            inner = _get(msg, "o_t_ee")
            stamp_inner, frame_id = _header(inner)
            stamp = stamp_inner or stamp
            pose = _get(inner, "pose")
            value = (*_xyz(_get(pose, "position")), *_xyzw(_get(pose, "orientation")))
        elif kind == "geometry_msgs/TransformStamped":
            transform = _get(msg, "transform")
            value = (*_xyz(_get(transform, "translation")), *_xyzw(_get(transform, "rotation")))
        else:
            pose = _get(msg, "pose")
            if kind in ("nav_msgs/Odometry", "geometry_msgs/PoseWithCovarianceStamped"):
                pose = _get(pose, "pose")
            value = (*_xyz(_get(pose, "position")), *_xyzw(_get(pose, "orientation")))
        self.stamps.append(stamp)
        self.log_times.append(log_time)
        self.values.append(value)
        self.frame_ids.add(frame_id)

    def arrays(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(times (n,), positions (n, 3), quaternions (n, 4))``, unsorted, not normalised.

        Times are header stamps, or log times when the stamps are zero.
        """
        times = choose_times(self.stamps, self.log_times)
        if not self.values:
            return times, np.zeros((0, 3)), np.zeros((0, 4))
        if self.msgtype == "franka_msgs/FrankaState":
            matrices = np.stack(self.values).reshape(-1, 4, 4).transpose(0, 2, 1)
            positions = matrices[:, :3, 3].copy()
            rotations = matrices[:, :3, :3]
            finite = np.isfinite(rotations).all(axis=(1, 2))
            quats = np.full((len(matrices), 4), np.nan)
            if finite.any():
                quats[finite] = Rotation.from_matrix(rotations[finite]).as_quat()
            return times, positions, quats
        values = np.asarray(self.values, dtype=np.float64)
        return times, values[:, :3], values[:, 3:]


def choose_times(stamps: list[float], log_times: list[float]) -> FloatArray:
    """Header stamps when every one is set, else log times."""
    stamp_array = np.asarray(stamps, dtype=np.float64)
    if len(stamp_array) and (stamp_array > 0).all():
        return stamp_array
    return np.asarray(log_times, dtype=np.float64)


@dataclass
class TfEdgeSamples:
    """Samples of one TF edge: the pose of ``child`` in ``parent``."""

    parent: str
    child: str
    static: bool
    times: list[float] = field(default_factory=list)
    values: list[tuple[float, ...]] = field(default_factory=list)

    def arrays(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(times (n,), positions (n, 3), quaternions (n, 4))``, unsorted."""
        values = np.asarray(self.values, dtype=np.float64).reshape(-1, 7)
        return np.asarray(self.times, dtype=np.float64), values[:, :3], values[:, 3:]


def _tf_items(msgtype: str, msg: Any) -> Iterator[tuple[float, str, str, tuple[float, ...]]]:
    if msgtype == "foxglove.FrameTransform":
        items: Any = [msg]
    else:
        items = _get(msg, "transforms") or []
    for item in items:
        if msgtype.startswith("foxglove"):
            stamp = stamp_seconds(_get(item, "timestamp"))
            parent = str(_get(item, "parent_frame_id") or "")
            child = str(_get(item, "child_frame_id") or "")
            translation, rotation = _get(item, "translation"), _get(item, "rotation")
        else:
            stamp, parent = _header(item)
            child = str(_get(item, "child_frame_id") or "")
            transform = _get(item, "transform")
            translation, rotation = _get(transform, "translation"), _get(transform, "rotation")
        yield stamp, parent.lstrip("/"), child.lstrip("/"), (*_xyz(translation), *_xyzw(rotation))


@dataclass
class TfAccumulator:
    """Collects every edge of ``/tf`` and ``/tf_static`` messages."""

    edges: dict[tuple[str, str], TfEdgeSamples] = field(default_factory=dict)

    def add(self, msgtype: str, msg: Any, log_time: float, static: bool) -> None:
        """Take one TF message (several transforms)."""
        for stamp, parent, child, value in _tf_items(msgtype, msg):
            key = (parent, child)
            edge = self.edges.get(key)
            if edge is None:
                edge = self.edges[key] = TfEdgeSamples(parent, child, static)
            edge.static = edge.static and static
            edge.times.append(stamp if stamp > 0 else log_time)
            edge.values.append(value)


@dataclass
class JointStateAccumulator:
    """Collects the summed positions of the finger joints of sensor_msgs/JointState.

    Attributes:
        finger: Matches the names of the joints that make up the width.
        fingers: The finger joints found (empty until a message has some).
        names_seen: Every joint name seen on the topic, in order.
    """

    finger: re.Pattern[str]
    fingers: tuple[str, ...] = ()
    names_seen: list[str] = field(default_factory=list)
    stamps: list[float] = field(default_factory=list)
    log_times: list[float] = field(default_factory=list)
    widths: list[float] = field(default_factory=list)
    _index: dict[tuple[str, ...], list[int]] = field(default_factory=dict)

    def add(self, msg: Any, log_time: float) -> None:
        """Take one message; messages without finger joints (arm-only) are skipped."""
        names = tuple(str(n) for n in (_get(msg, "name") or ()))
        index = self._index.get(names)
        if index is None:
            index = self._index[names] = [i for i, n in enumerate(names) if self.finger.search(n)]
            self.names_seen.extend(n for n in names if n not in self.names_seen)
            if index and not self.fingers:
                self.fingers = tuple(names[i] for i in index)
        if not index:
            return
        positions = _get(msg, "position")
        if positions is None or len(positions) < len(names):
            return
        stamp, _ = _header(msg)
        self.stamps.append(stamp)
        self.log_times.append(log_time)
        self.widths.append(float(sum(float(positions[i]) for i in index)))

    def arrays(self) -> tuple[FloatArray, FloatArray]:
        """``(times (n,), widths (n,))``, unsorted."""
        return choose_times(self.stamps, self.log_times), np.asarray(self.widths, dtype=np.float64)


@dataclass
class ScalarAccumulator:
    """Collects std_msgs Float32/Float64 (a width) or Bool (true = closed)."""

    binary: bool
    log_times: list[float] = field(default_factory=list)
    values: list[float] = field(default_factory=list)

    def add(self, msg: Any, log_time: float) -> None:
        """Take one message (std_msgs has no header: the log time is used)."""
        data = _get(msg, "data")
        value = (
            (1.0 if data else 0.0) if self.binary else float(data if data is not None else math.nan)
        )
        self.log_times.append(log_time)
        self.values.append(value)

    def arrays(self) -> tuple[FloatArray, FloatArray]:
        """``(times (n,), values (n,))``, unsorted."""
        return np.asarray(self.log_times, dtype=np.float64), np.asarray(
            self.values, dtype=np.float64
        )
