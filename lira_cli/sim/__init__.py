"""A seeded simulator of pick-and-place demonstrations, for the sample data and the tests."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Literal

from ..recording.mcap import write_mcap
from ..recording.rosbag1 import write_rosbag1
from ..recording.rosbag2 import write_rosbag2
from ..recording.typesys import TypeRegistry
from .conventions import Msg
from .franka_msgs import ROS1_TYPES, ROS2_TYPES

Container = Literal[
    "bag",
    "bag-lz4",
    "bag-bz2",
    "mcap",
    "mcap-ros1",
    "mcap-json",
    "rosbag2",
    "rosbag2-mcap",
    "rosbag2-zstd",
]


def registry(ros_version: Literal[1, 2]) -> TypeRegistry:
    """Standard types plus the franka_msgs (and, for ROS1, tf2_msgs) definitions."""
    return TypeRegistry(ros_version, ROS1_TYPES if ros_version == 1 else ROS2_TYPES)


def write_recording(path: Path, messages: Sequence[Msg], container: Container) -> None:
    """Write simulated messages with the real writers (rosbags, mcap).

    Args:
        path: ``.bag``, ``.mcap`` or a rosbag2 directory (must not exist).
        messages: ``(topic, msgtype, time_ns, fields)`` in time order.
        container: ``bag`` (ROS1; ``-lz4``/``-bz2`` chunk compression), ``mcap``
            (ROS2 profile), ``mcap-ros1``, ``mcap-json``, ``rosbag2`` (sqlite3),
            ``rosbag2-zstd`` (sqlite3, every message zstd-compressed) or ``rosbag2-mcap``.
    """
    if container.startswith("bag"):
        compression = container.partition("-")[2] or "none"
        write_rosbag1(path, messages, registry=registry(1), compression=compression)  # type: ignore[arg-type]
    elif container == "mcap":
        write_mcap(path, messages, profile="ros2", registry=registry(2))
    elif container == "mcap-ros1":
        write_mcap(path, messages, profile="ros1", registry=registry(1))
    elif container == "mcap-json":
        write_mcap(path, messages, profile="json")
    else:
        write_rosbag2(
            path,
            messages,
            registry=registry(2),
            storage="mcap" if container == "rosbag2-mcap" else "sqlite3",
            compression="message" if container == "rosbag2-zstd" else "none",
        )
