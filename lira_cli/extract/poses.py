"""Pose messages: one reader per message type, and the accumulator of a pose topic."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from ..geometry.transforms import FloatArray
from .fields import choose_times, get, header, xyz, xyzw

#: The numbers of one message's pose: ``x y z qx qy qz qw``, or a reader's own layout.
Values = Sequence[float] | FloatArray
#: ``(stamp, frame_id, values)`` of one message.
Sample = tuple[float, str, Values]


def _split(values: list[Values]) -> tuple[FloatArray, FloatArray]:
    array = np.asarray(values, dtype=np.float64).reshape(-1, 7)
    return array[:, :3], array[:, 3:]


@dataclass(frozen=True)
class PoseReader:
    """How one message type carries a pose.

    Attributes:
        sample: Stamp, frame id and values of one message; by default the
            values are ``x y z qx qy qz qw``.
        arrays: Values of every message to ``(n, 3)`` positions and ``(n, 4)``
            quaternions (not normalised; NaN where a rotation is unusable).
        child_frame_id: The frame the pose describes, where the message names it.
        robot_state: An end-effector pose in the arm's base (``O``) frame; with
            no frame id, that frame is the arm's ``*_link0``.
    """

    sample: Callable[[Any], Sample]
    arrays: Callable[[list[Values]], tuple[FloatArray, FloatArray]] = _split
    child_frame_id: Callable[[Any], str] = lambda _: ""
    robot_state: bool = False


def _pose_stamped(msg: Any) -> Sample:
    # Also foxglove.PoseInFrame, whose timestamp and frame_id stand where a header would.
    stamp, frame_id = header(msg)
    pose = get(msg, "pose")
    return stamp, frame_id, (*xyz(get(pose, "position")), *xyzw(get(pose, "orientation")))


def _pose_with_covariance(msg: Any) -> Sample:
    stamp, frame_id = header(msg)
    pose = get(get(msg, "pose"), "pose")
    return stamp, frame_id, (*xyz(get(pose, "position")), *xyzw(get(pose, "orientation")))


def _transform_stamped(msg: Any) -> Sample:
    stamp, frame_id = header(msg)
    transform = get(msg, "transform")
    return (
        stamp,
        frame_id,
        (*xyz(get(transform, "translation")), *xyzw(get(transform, "rotation"))),
    )


def _child(msg: Any) -> str:
    return str(get(msg, "child_frame_id") or "")


def _o_t_ee(msg: Any) -> Sample:
    stamp, frame_id = header(msg)
    return stamp, frame_id, np.asarray(get(msg, "O_T_EE"), dtype=np.float64)


def _column_major_matrices(values: list[Values]) -> tuple[FloatArray, FloatArray]:
    """FrankaState's ``O_T_EE``: a 4x4 matrix stored column-major."""
    matrices = np.stack([np.asarray(v) for v in values]).reshape(-1, 4, 4).transpose(0, 2, 1)
    positions = matrices[:, :3, 3].copy()
    rotations = matrices[:, :3, :3]
    finite = np.isfinite(rotations).all(axis=(1, 2))
    quats = np.full((len(matrices), 4), np.nan)
    if finite.any():
        quats[finite] = Rotation.from_matrix(rotations[finite]).as_quat()
    return positions, quats


def _franka_robot_state(msg: Any) -> Sample:
    stamp, _ = header(msg)
    inner = get(msg, "o_t_ee")
    stamp_inner, frame_id = header(inner)
    pose = get(inner, "pose")
    return (
        stamp_inner or stamp,
        frame_id,
        (*xyz(get(pose, "position")), *xyzw(get(pose, "orientation"))),
    )


#: Message type to its pose reader: adding an end-effector or object message type is one entry.
POSE_READERS: dict[str, PoseReader] = {
    "geometry_msgs/PoseStamped": PoseReader(_pose_stamped),
    "geometry_msgs/TransformStamped": PoseReader(_transform_stamped, child_frame_id=_child),
    "geometry_msgs/PoseWithCovarianceStamped": PoseReader(_pose_with_covariance),
    "nav_msgs/Odometry": PoseReader(_pose_with_covariance, child_frame_id=_child),
    "franka_msgs/FrankaState": PoseReader(_o_t_ee, arrays=_column_major_matrices, robot_state=True),
    "franka_msgs/FrankaRobotState": PoseReader(_franka_robot_state, robot_state=True),
    "foxglove.PoseInFrame": PoseReader(_pose_stamped),
}


@dataclass
class PoseAccumulator:
    """Collects the poses of one topic.

    Attributes:
        msgtype: The topic's type (a key of :data:`POSE_READERS`).
        child_frame_id: The frame the poses describe, from the first message that names it.
    """

    msgtype: str
    child_frame_id: str = ""
    stamps: list[float] = field(default_factory=list)
    log_times: list[float] = field(default_factory=list)
    values: list[Values] = field(default_factory=list)
    frame_ids: set[str] = field(default_factory=set)

    @property
    def reader(self) -> PoseReader:
        """The reader of the topic's type."""
        return POSE_READERS[self.msgtype]

    def add(self, msg: Any, log_time: float) -> None:
        """Take one message."""
        if not self.stamps:
            self.child_frame_id = self.reader.child_frame_id(msg)
        stamp, frame_id, value = self.reader.sample(msg)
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
        positions, quats = self.reader.arrays(self.values)
        return times, positions, quats
