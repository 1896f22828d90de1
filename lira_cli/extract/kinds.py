"""Which message types lira reads and the kind of data each gives (the type registries' index)."""

from __future__ import annotations

import re
from typing import Literal

from ..recording import TopicStats
from .poses import POSE_READERS
from .tf import TF_READERS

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
