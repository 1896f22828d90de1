"""ROS1 bags written with rosbags' writer, uncompressed or with bz2/lz4 chunks.

rosbags compresses an lz4 chunk as one LZ4 frame with its content size and
without a content checksum; ROS 1's own decoder (roslz4, used by ``rosbag
play`` and python3-rosbag) accepts only frames without a content size, with
independent blocks and with a content checksum, as ``rosbag record`` writes
them, and refuses the others with ``ROSLZ4_DATA_ERROR``. So lz4 chunks are
compressed here in that form (every LZ4 reader decodes it, rosbags' too).
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import Any, Literal

import lz4.frame
from rosbags.rosbag1 import Writer

from .base import write_messages
from .typesys import TypeRegistry

Compression = Literal["none", "bz2", "lz4"]


def roslz4_frame(data: bytes) -> bytes:
    """``data`` as one LZ4 frame that roslz4 decodes: independent blocks, a content checksum,
    no content size, no block checksums."""
    return bytes(
        lz4.frame.compress(
            data,
            compression_level=0,
            block_size=lz4.frame.BLOCKSIZE_MAX1MB,
            block_linked=False,
            content_checksum=True,
            block_checksum=False,
            store_size=False,
        )
    )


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
        if compression == "lz4":
            writer.compressor = roslz4_frame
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
