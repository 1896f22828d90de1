"""ROS1 bags written with rosbags' writer, uncompressed or with bz2/lz4 chunks."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import Any, Literal

from rosbags.rosbag1 import Writer

from .base import write_messages
from .typesys import TypeRegistry

Compression = Literal["none", "bz2", "lz4"]


def write_rosbag1(
    path: Path,
    messages: Iterable[tuple[str, str, int, dict[str, Any]]],
    *,
    registry: TypeRegistry,
    compression: Compression = "none",
) -> None:
    """Write a ROS1 bag with rosbags' writer.

    Args:
        path: Output ``.bag`` file (must not exist).
        messages: ``(topic, msgtype, time_ns, fields)`` in time order.
        registry: ROS1 message types.
        compression: Chunk compression.
    """
    writer = Writer(path)
    if compression != "none":
        writer.set_compression(
            Writer.CompressionFormat.BZ2 if compression == "bz2" else Writer.CompressionFormat.LZ4
        )
    with writer:

        def add(topic: str, msgtype: str) -> Any:
            text, md5 = registry.definition(msgtype)
            return writer.add_connection(topic, registry.fullname(msgtype), msgdef=text, md5sum=md5)

        write_messages(
            messages,
            add,
            lambda conn, t, msgtype, fields: writer.write(
                conn, t, registry.serialize(msgtype, fields)
            ),
        )
