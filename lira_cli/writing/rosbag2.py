"""rosbag2 directories written with rosbags' writer: sqlite3 or mcap storage, optional zstd."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import Any, Literal

from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer

from .base import write_messages
from .typesys import TypeRegistry


def write_rosbag2(
    path: Path,
    messages: Iterable[tuple[str, str, int, dict[str, Any]]],
    *,
    registry: TypeRegistry,
    storage: Literal["sqlite3", "mcap"] = "sqlite3",
    compression: Literal["none", "message", "file"] = "none",
) -> None:
    """Write a rosbag2 directory with rosbags' writer.

    Args:
        path: Output directory (must not exist).
        messages: ``(topic, msgtype, time_ns, fields)`` in time order.
        registry: ROS2 message types.
        storage: Storage plugin.
        compression: zstd compression of every message or of every storage file.
    """
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    writer = Writer(path, version=9, storage_plugin=plugin)
    if compression != "none":
        mode = CompressionMode.MESSAGE if compression == "message" else CompressionMode.FILE
        writer.set_compression(mode, CompressionFormat.ZSTD)
    with writer:

        def add(topic: str, msgtype: str) -> Any:
            text, rihs = registry.definition(msgtype)
            return writer.add_connection(
                topic, registry.fullname(msgtype), msgdef=text, rihs01=rihs
            )

        write_messages(
            messages,
            add,
            lambda conn, t, msgtype, fields: writer.write(
                conn, t, registry.serialize(msgtype, fields)
            ),
        )
