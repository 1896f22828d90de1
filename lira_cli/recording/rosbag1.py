"""ROS1 bags (format 2.0), uncompressed or with bz2/lz4 chunks.

Messages are decoded with the definitions each connection carries. The index
is read with numpy (:mod:`.rosbag1_records`); a bag whose index is missing or
cut (a recorder that was killed leaves a ``.bag.active``) is read record by
record up to the damage.
"""

from __future__ import annotations

import struct
from collections.abc import Collection, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import RecordingError
from .base import (
    Block,
    Codec,
    ConnectionInfo,
    ConnectionStats,
    Message,
    ReadReport,
    TopicStats,
    decoded_messages,
    definition_problem,
    gathered,
    ros_type_name,
    topics_from_connections,
    until_damage,
)
from .rosbag1_chunks import indexed_blocks
from .rosbag1_records import (
    MAGIC,
    BagIndex,
    read_index,
    scan_records,
)
from .typesys import codec_for


@dataclass
class _Connection:
    """One connection (publisher of one type on one topic)."""

    key: Any
    topic: str
    msgtype: str
    definition: str
    count: int = 0
    first: float | None = None
    last: float | None = None

    def codec(self) -> tuple[Codec, str | None]:
        """A codec from the connection's own definition."""
        return codec_for("ros1", self.msgtype, "msg", self.definition)

    @property
    def info(self) -> ConnectionInfo:
        return self.topic, self.msgtype, self.codec

    def saw(self, time: float) -> None:
        self.count += 1
        self.first = time if self.first is None else min(self.first, time)
        self.last = time if self.last is None else max(self.last, time)


class Rosbag1Recording:
    """A ROS1 bag opened for reading.

    Raises:
        RecordingError: The file is not a ROS1 bag of format 2.0.
    """

    format_name = "ROS1 bag"

    def __init__(self, path: Path) -> None:
        self.path = path
        self.report = ReadReport()
        with path.open("rb") as stream:
            if stream.read(len(MAGIC)) != MAGIC:
                msg = f"{path}: not a ROS1 bag of format 2.0 (bad magic line)"
                raise RecordingError(msg)
        self._index: BagIndex | None = None
        self._open_problem: str | None = None
        self._connections: dict[int, _Connection] = {}
        try:
            with path.open("rb") as stream:
                index = read_index(stream)
        except (ValueError, EOFError, struct.error) as err:  # a bad name is a UnicodeDecodeError
            # No or damaged index: read the records themselves.
            not_indexed = "not indexed" in str(err)
            self._open_problem = (
                "it has no index (the recorder did not close it)"
                if not_indexed
                else "its index is cut or damaged"
            )
            self._scan_connections()
        else:
            self._index = index
            self._connections = _indexed_connections(index)

    def close(self) -> None:
        """Nothing stays open between reads."""

    def topics(self) -> list[TopicStats]:
        """Every topic with its types, counts and time span."""
        return topics_from_connections(
            ConnectionStats(
                c.topic, c.msgtype, c.count, c.first, c.last, definition_problem(c.codec), "ros1"
            )
            for c in self._connections.values()
        )

    def container(self) -> dict[str, str]:
        """Chunk count and compression, from the index (unknown without one)."""
        if self._index is None:
            return {"index": "missing or damaged"}
        infos = self._index.chunks
        facts = {"chunks": str(len(infos))}
        if infos:
            facts["compression"] = infos[0].compression
        return facts

    def messages(self, topics: Collection[str]) -> Iterator[Message]:
        """Decode the messages of ``topics`` one by one; damage ends the iteration early."""
        return decoded_messages(self.blocks(topics), self.report)

    def blocks(self, topics: Collection[str]) -> Iterator[Block]:
        """The raw messages of ``topics``, a block per connection and chunk."""
        wanted = {key: conn for key, conn in self._connections.items() if conn.topic in topics}
        if not wanted:
            return
        if self._index is None:
            # This walk meets again what the walk over the connections met: said once.
            self.report.damage = None
            with self.path.open("rb") as stream:
                found = scan_records(stream, self.report)
                raw = (p for kind, p in found if kind == "msg" and p[0] in wanted)
                yield from gathered(raw, lambda key: wanted[key].info)
            self.report.damage = self._scan_damage(self.report.damage)
            return
        with self.path.open("rb") as stream:
            infos = {key: conn.info for key, conn in wanted.items()}
            blocks = indexed_blocks(stream.fileno(), self._index, infos)
            yield from until_damage(blocks, self.report)

    def _scan_damage(self, found: str | None) -> str:
        """What the walk over the records met: no index, and the damage that ended it."""
        read = sum(c.count for c in self._connections.values())
        return f"{self._open_problem}: read record by record, {read} messages" + (
            f", until {found}" if found else ""
        )

    def _scan_connections(self) -> None:
        with self.path.open("rb") as stream:
            found = list(scan_records(stream, self.report))
        for kind, payload in found:
            if kind == "conn":
                conn_id, topic, msgtype, definition = payload
                self._connections.setdefault(
                    conn_id, _Connection(conn_id, topic, ros_type_name(msgtype), definition)
                )
            else:
                conn_id, timestamp, _ = payload
                if conn_id in self._connections:
                    self._connections[conn_id].saw(timestamp / 1e9)
        # Said at once, whether or not any topic is read later (lira topics may read none),
        # with the span the walk covered; reading the messages says it again.
        self.report.damage = self._scan_damage(self.report.damage)
        for conn in self._connections.values():
            if conn.first is not None and conn.last is not None:
                self.report.saw(conn.first)
                self.report.saw(conn.last)


def _indexed_connections(index: BagIndex) -> dict[int, _Connection]:
    """Connections with counts and spans from the index of an intact bag."""
    spans = index.spans
    connections = {}
    for conn_id, topic, msgtype, definition in index.connections:
        count, first, last = spans.get(conn_id, (0, None, None))
        connections[conn_id] = _Connection(
            conn_id,
            topic,
            ros_type_name(msgtype),
            definition,
            count,
            None if first is None else first / 1e9,
            None if last is None else last / 1e9,
        )
    return connections
