"""Writing recordings with the real writers (rosbags, mcap): for the simulator and the tests.

One module per container (``mcap``, ``rosbag1``, ``rosbag2``), ``typesys``
for the message types they serialise, and :func:`write_recording` to pick
one by name.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Literal

from .base import Record
from .mcap import write_mcap
from .rosbag1 import write_rosbag1
from .rosbag2 import write_rosbag2
from .typesys import TypeRegistry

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


def write_recording(
    path: Path,
    messages: Sequence[Record],
    container: Container,
    registry: Callable[[Literal[1, 2]], TypeRegistry],
) -> None:
    """Write messages with the container's real writer.

    Args:
        path: ``.bag``, ``.mcap`` or a rosbag2 directory (must not exist).
        messages: ``(topic, msgtype, time_ns, fields)`` in time order.
        container: ``bag`` (ROS1; ``-lz4``/``-bz2`` chunk compression), ``mcap``
            (ROS2 profile), ``mcap-ros1``, ``mcap-json``, ``rosbag2`` (sqlite3),
            ``rosbag2-zstd`` (sqlite3, every message zstd-compressed) or ``rosbag2-mcap``.
        registry: The message types for ROS 1 or ROS 2.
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


__all__ = [
    "Container",
    "Record",
    "TypeRegistry",
    "write_mcap",
    "write_recording",
    "write_rosbag1",
    "write_rosbag2",
]
