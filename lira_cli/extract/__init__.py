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

from .collect import Collector, collect
from .gripper import JointStateAccumulator, ScalarAccumulator
from .kinds import (
    BOOL_TYPES,
    FINGER_JOINT,
    GRIPPER_TYPES_TEXT,
    JOINT_STATE_TYPES,
    WIDTH_TYPES,
    Kind,
    is_robot_state,
    is_tf_topic,
    kind_of,
)
from .poses import POSE_READERS, PoseAccumulator, PoseReader
from .tf import TF_READERS, TfAccumulator, TfEdgeSamples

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
    "collect",
    "is_robot_state",
    "is_tf_topic",
    "kind_of",
]
