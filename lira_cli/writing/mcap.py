"""MCAP files written with the ``mcap`` writer: ROS2 (cdr), ROS1 (ros1) and JSON channels."""

from __future__ import annotations

import json
from collections.abc import Iterable
from pathlib import Path
from typing import Any, Literal

from mcap.writer import CompressionType, Writer

from ..recording.base import ros_type_name
from .base import write_messages
from .typesys import TypeRegistry

Profile = Literal["ros2", "ros1", "json"]


def write_mcap(
    path: Path,
    messages: Iterable[tuple[str, str, int, dict[str, Any]]],
    *,
    profile: Profile,
    registry: TypeRegistry | None = None,
    chunk_size: int = 256 * 1024,
    compression: Literal["zstd", "lz4", "none"] = "zstd",
) -> None:
    """Write an MCAP file with the ``mcap`` writer.

    Args:
        path: Output file.
        messages: ``(topic, msgtype, log_time_ns, fields)`` in time order;
            ``fields`` are nested dicts with ROS field names.
        profile: ``"ros2"`` (cdr + ros2msg), ``"ros1"`` (ros1 + ros1msg) or
            ``"json"`` (json + jsonschema, schema named after the ROS type).
        registry: Message types for the ROS profiles.
        chunk_size: Chunk size in bytes.
        compression: How chunks are compressed (``none``: stored as they are).
    """
    with path.open("wb") as stream:
        writer = Writer(
            stream, chunk_size=chunk_size, compression=CompressionType[compression.upper()]
        )
        writer.start(profile="" if profile == "json" else profile, library="lira simulator")

        def write(channel: int, log_time: int, msgtype: str, fields: dict[str, Any]) -> None:
            if profile == "json":
                data = json.dumps(fields).encode()
            else:
                assert registry is not None
                data = registry.serialize(msgtype, fields)
            writer.add_message(channel, log_time=log_time, data=data, publish_time=log_time)

        write_messages(
            messages,
            lambda topic, msgtype: _register(writer, topic, msgtype, profile, registry),
            write,
        )
        writer.finish()  # type: ignore[no-untyped-call]


def _register(
    writer: Writer, topic: str, msgtype: str, profile: Profile, registry: TypeRegistry | None
) -> int:
    if profile == "json":
        schema = json.dumps({"title": msgtype, "type": "object"}).encode()
        schema_id = writer.register_schema(name=msgtype, encoding="jsonschema", data=schema)
        return int(
            writer.register_channel(topic=topic, message_encoding="json", schema_id=schema_id)
        )
    assert registry is not None
    text, _ = registry.definition(msgtype)
    name = registry.fullname(msgtype) if profile == "ros2" else ros_type_name(msgtype)
    schema_id = writer.register_schema(
        name=name, encoding="ros2msg" if profile == "ros2" else "ros1msg", data=text.encode()
    )
    return int(
        writer.register_channel(
            topic=topic,
            message_encoding="cdr" if profile == "ros2" else "ros1",
            schema_id=schema_id,
        )
    )
