"""What lira understands of ROS (and Foxglove JSON) messages, turned into arrays.

The only place that knows message types and their fields. Every type lira
uses is registered here with the kind of data it gives:

- ``tf``: ``/tf`` and ``/tf_static`` (:data:`~.tf.TF_READERS`);
- ``pose``: one pose per message (:data:`~.poses.POSE_READERS`), some of
  them a robot's end-effector state;
- ``joints``: sensor_msgs/JointState, whose finger joints add up to a width;
- ``width`` and ``bool``: std_msgs scalars, a width or a closed flag.

:class:`Collector` takes decoded messages one at a time and hands back
numpy arrays per topic; no message object leaves this package.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Literal

from ..recording import Message, TopicStats
from .gripper import JointStateAccumulator, ScalarAccumulator
from .poses import POSE_READERS, PoseAccumulator, PoseReader
from .tf import TF_READERS, TfAccumulator, TfEdgeSamples

Kind = Literal["tf", "pose", "joints", "width", "bool"]

JOINT_STATE_TYPES = frozenset({"sensor_msgs/JointState"})
WIDTH_TYPES = frozenset({"std_msgs/Float32", "std_msgs/Float64"})
BOOL_TYPES = frozenset({"std_msgs/Bool"})
#: How the gripper types read in messages to the user.
GRIPPER_TYPES_TEXT = "sensor_msgs/JointState, std_msgs Float32/Float64 or Bool"

#: Joints whose positions add up to the gripper width.
FINGER_JOINT = re.compile(r"finger", re.IGNORECASE)


def is_tf_topic(stats: TopicStats) -> bool:
    """``/tf`` or ``/tf_static`` (any spelling of the slash) of a TF type."""
    return stats.topic.lstrip("/") in ("tf", "tf_static") and any(
        t in TF_READERS for t in stats.msgtypes
    )


def kind_of(stats: TopicStats) -> Kind | None:
    """The kind of data a topic gives, None when lira does not use its type."""
    types = set(stats.msgtypes)
    if is_tf_topic(stats):
        return "tf"
    if types & POSE_READERS.keys():
        return "pose"
    if types & JOINT_STATE_TYPES:
        return "joints"
    if types & WIDTH_TYPES:
        return "width"
    if types & BOOL_TYPES:
        return "bool"
    return None


def is_robot_state(msgtype: str) -> bool:
    """A robot state message: an end-effector pose in the arm's base frame."""
    reader = POSE_READERS.get(msgtype)
    return reader is not None and reader.robot_state


@dataclass
class Collector:
    """Per topic, the accumulator its kind needs; the TF topics share one.

    Args:
        kinds: The kind of every topic to collect.
    """

    kinds: dict[str, Kind]
    tf: TfAccumulator = field(default_factory=TfAccumulator)
    poses: dict[str, PoseAccumulator] = field(default_factory=dict)
    joints: dict[str, JointStateAccumulator] = field(default_factory=dict)
    scalars: dict[str, ScalarAccumulator] = field(default_factory=dict)

    def add(self, message: Message) -> None:
        """Take one decoded message of a collected topic."""
        topic = message.topic
        kind = self.kinds[topic]
        if kind == "tf":
            static = topic.lstrip("/") == "tf_static"
            self.tf.add(message.msgtype, message.data, message.time, static)
        elif kind == "pose":
            pose = self.poses.get(topic)
            if pose is None:
                pose = self.poses[topic] = PoseAccumulator(message.msgtype)
            pose.add(message.data, message.time)
        elif kind == "joints":
            joints = self.joints.get(topic)
            if joints is None:
                joints = self.joints[topic] = JointStateAccumulator(FINGER_JOINT)
            joints.add(message.data, message.time)
        else:
            scalar = self.scalars.get(topic)
            if scalar is None:
                scalar = self.scalars[topic] = ScalarAccumulator(binary=kind == "bool")
            scalar.add(message.data, message.time)


__all__ = [
    "BOOL_TYPES",
    "FINGER_JOINT",
    "GRIPPER_TYPES_TEXT",
    "JOINT_STATE_TYPES",
    "POSE_READERS",
    "TF_READERS",
    "WIDTH_TYPES",
    "Collector",
    "JointStateAccumulator",
    "Kind",
    "PoseAccumulator",
    "PoseReader",
    "ScalarAccumulator",
    "TfAccumulator",
    "TfEdgeSamples",
    "is_robot_state",
    "is_tf_topic",
    "kind_of",
]
