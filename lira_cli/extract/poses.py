"""Pose messages: one reader per message type, and the accumulator of a pose topic."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..arrays import distinct
from ..geometry.transforms import FloatArray, matrix_quaternions
from .fields import choose_times, get, header, stamp_columns, time_paths, xyz, xyzw
from .rows import Rows

#: The numbers of one message's pose: ``x y z qx qy qz qw``, or a reader's own layout.
Values = Sequence[float] | FloatArray
#: ``(stamp, frame_id, values)`` of one message.
Sample = tuple[float, str, Values]


def _split(values: FloatArray) -> tuple[FloatArray, FloatArray]:
    array = np.asarray(values, dtype=np.float64).reshape(-1, 7)
    return array[:, :3], array[:, 3:]


@dataclass(frozen=True)
class PoseColumns:
    """Where a pose message type keeps its pose, as columns (see :mod:`lira_cli.recording.columns`).

    Attributes:
        header: The path of the header (stamp and frame id).
        values: The paths whose columns, side by side, are the reader's values.
        child_frame_id: The path of the child frame id, if the type has one.
    """

    header: str
    values: tuple[str, ...]
    child_frame_id: str | None = None

    @property
    def paths(self) -> frozenset[str]:
        """Every path read."""
        child = (self.child_frame_id,) if self.child_frame_id else ()
        return frozenset(
            (*time_paths(f"{self.header}.stamp"), f"{self.header}.frame_id", *self.values, *child)
        )


def _pose_paths(prefix: str) -> tuple[str, ...]:
    return (
        *(f"{prefix}.position.{a}" for a in "xyz"),
        *(f"{prefix}.orientation.{a}" for a in "xyzw"),
    )


def _transform_paths(prefix: str) -> tuple[str, ...]:
    return (
        *(f"{prefix}.translation.{a}" for a in "xyz"),
        *(f"{prefix}.rotation.{a}" for a in "xyzw"),
    )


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
        columns: Where the pose lies when messages are read as columns; None
            when they are decoded one by one.
    """

    sample: Callable[[Any], Sample]
    arrays: Callable[[FloatArray], tuple[FloatArray, FloatArray]] = _split
    child_frame_id: Callable[[Any], str] = lambda _: ""
    robot_state: bool = False
    columns: PoseColumns | None = None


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


def _column_major_matrices(values: FloatArray) -> tuple[FloatArray, FloatArray]:
    """FrankaState's ``O_T_EE``: a 4x4 matrix stored column-major."""
    matrices = np.asarray(values, dtype=np.float64).reshape(-1, 4, 4).transpose(0, 2, 1)
    positions = matrices[:, :3, 3].copy()
    rotations = matrices[:, :3, :3]
    usable = np.isfinite(rotations).all(axis=(1, 2))
    with np.errstate(all="ignore"):
        # A rotation of zeros or a mirror is no pose: NaN, dropped with a warning later.
        usable[usable] = np.linalg.det(rotations[usable]) > 1e-9
    quats = np.full((len(matrices), 4), np.nan)
    if usable.any():
        quats[usable] = matrix_quaternions(rotations[usable])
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
    "geometry_msgs/PoseStamped": PoseReader(
        _pose_stamped, columns=PoseColumns("header", _pose_paths("pose"))
    ),
    "geometry_msgs/TransformStamped": PoseReader(
        _transform_stamped,
        child_frame_id=_child,
        columns=PoseColumns("header", _transform_paths("transform"), "child_frame_id"),
    ),
    "geometry_msgs/PoseWithCovarianceStamped": PoseReader(
        _pose_with_covariance, columns=PoseColumns("header", _pose_paths("pose.pose"))
    ),
    "nav_msgs/Odometry": PoseReader(
        _pose_with_covariance,
        child_frame_id=_child,
        columns=PoseColumns("header", _pose_paths("pose.pose"), "child_frame_id"),
    ),
    "franka_msgs/FrankaState": PoseReader(
        _o_t_ee,
        arrays=_column_major_matrices,
        robot_state=True,
        columns=PoseColumns("header", ("O_T_EE",)),
    ),
    "franka_msgs/FrankaRobotState": PoseReader(_franka_robot_state, robot_state=True),
    "foxglove.PoseInFrame": PoseReader(_pose_stamped),
}


@dataclass
class PoseAccumulator:
    """Collects the poses of one topic.

    Attributes:
        msgtype: The topic's type (a key of :data:`POSE_READERS`).
        child_frame_id: The frame the poses describe, from the topic's first message.
    """

    msgtype: str
    child_frame_id: str = ""
    rows: Rows = field(default_factory=lambda: Rows(("stamp", "log_time", "values")))
    frame_ids: set[str] = field(default_factory=set)

    @property
    def reader(self) -> PoseReader:
        """The reader of the topic's type."""
        return POSE_READERS[self.msgtype]

    def _child(self, key: tuple[int, int], child: str) -> None:
        if self.rows.first is None or key < self.rows.first:
            self.child_frame_id = child

    def add(self, msg: Any, log_time: float, order: int) -> None:
        """Take one decoded message, at position ``order`` in the file."""
        self._child((order, 0), self.reader.child_frame_id(msg))
        stamp, frame_id, value = self.reader.sample(msg)
        self.rows.append(order, 0, stamp, log_time, value)
        self.frame_ids.add(frame_id)

    def add_columns(
        self, columns: dict[str, np.ndarray], log_times: FloatArray, order: np.ndarray
    ) -> None:
        """Take a block of messages read as columns (see :attr:`PoseReader.columns`)."""
        spec = self.reader.columns
        assert spec is not None
        if not len(order):
            return
        if spec.child_frame_id:
            first = int(np.argmin(order))
            self._child((int(order[first]), 0), str(columns[spec.child_frame_id][first, 0]))
        self.frame_ids.update(distinct(columns[f"{spec.header}.frame_id"][:, 0]).tolist())
        stamps = stamp_columns(columns, f"{spec.header}.stamp")[:, 0]
        values = np.concatenate([columns[p].astype(np.float64) for p in spec.values], axis=1)
        self.rows.extend(order, 0, stamps, log_times, values)

    def arrays(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(times (n,), positions (n, 3), quaternions (n, 4))``, in file order, not normalised.

        Times are header stamps, or log times when the stamps are zero.
        """
        stamps, log_times, values = self.rows.arrays()
        times = choose_times(stamps, log_times)
        if not len(self.rows):
            return times, np.zeros((0, 3)), np.zeros((0, 4))
        positions, quats = self.reader.arrays(values)
        return times, positions, quats
