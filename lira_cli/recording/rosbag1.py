"""ROS1 bags (format 2.0), uncompressed or with bz2/lz4 chunks.

The only reader module that imports ``rosbags.rosbag1``. Messages are decoded with
the definitions each connection carries. A bag that rosbags refuses to open
because its index is missing or cut (a recorder that was killed leaves a
``.bag.active``) is read record by record up to the damage.
"""

from __future__ import annotations

import struct
from collections.abc import Collection, Iterator
from dataclasses import dataclass
from io import BytesIO
from pathlib import Path
from typing import Any, BinaryIO

from rosbags.rosbag1 import Reader, ReaderError

from ..errors import RecordingError
from .base import (
    ConnectionStats,
    Decoder,
    Decoding,
    Message,
    ReadReport,
    TopicStats,
    definition_problem,
    ros_type_name,
    topics_from_connections,
    until_damage,
)
from .codecs import decompress, decompress_prefix
from .typesys import make_decoder

MAGIC = b"#ROSBAG V2.0\n"


def sniff(path: Path, head: bytes) -> bool:
    """A ROS1 bag starts with its version line (the adapter checks it is 2.0)."""
    return head.startswith(b"#ROSBAG V")


_OP_MSG_DATA = 0x02
_OP_CHUNK = 0x05
_OP_CONNECTION = 0x07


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

    def decoder(self) -> tuple[Decoder, str | None]:
        """A decoder from the connection's own definition."""
        return make_decoder(self.msgtype, "ros1", "msg", self.definition)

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
        self._reader: Any = None
        self._open_problem: str | None = None
        self._connections: dict[Any, _Connection] = {}
        try:
            reader = Reader(path)
            reader.open()
        except (ReaderError, OSError, struct.error, ValueError, KeyError) as err:
            # No or damaged index: read the records themselves.
            not_indexed = "not indexed" in str(err)
            self._open_problem = (
                "it has no index (the recorder did not close it)"
                if not_indexed
                else "its index is cut or damaged"
            )
            self._scan_connections()
        else:
            self._reader = reader
            self._connections = _indexed_connections(reader)

    def close(self) -> None:
        """Close the bag."""
        if self._reader is not None:
            self._reader.close()

    def topics(self) -> list[TopicStats]:
        """Every topic with its types, counts and time span."""
        return topics_from_connections(
            ConnectionStats(
                c.topic, c.msgtype, c.count, c.first, c.last, definition_problem(c.decoder)
            )
            for c in self._connections.values()
        )

    def messages(self, topics: Collection[str]) -> Iterator[Message]:
        """Decode the messages of ``topics``; damage ends the iteration early."""
        wanted = {key: conn for key, conn in self._connections.items() if conn.topic in topics}
        decoding = Decoding(self.report)
        for key, timestamp, raw in self._raw(list(wanted)):
            conn = wanted[key]
            decoder = decoding.decoder(key, conn.topic, conn.msgtype, conn.decoder)
            if decoder is not None and (
                message := decoding.decode(decoder, raw, conn.topic, conn.msgtype, timestamp)
            ):
                yield message
        if self._open_problem is not None:
            found = f", and {self.report.damage}" if self.report.damage else ""
            self.report.damage = f"{self._open_problem}: read record by record{found}"

    def _raw(self, keys: list[Any]) -> Iterator[tuple[Any, int, bytes]]:
        if not keys:
            return
        if self._reader is None:
            wanted = set(keys)
            for kind, payload in _scan_records(self.path, self.report):
                if kind == "msg" and payload[0] in wanted:
                    yield payload
            return
        by_id = {key.id: key for key in keys}
        records = _indexed_messages(self.path, self._reader.chunk_infos, by_id)
        yield from until_damage(records, self.report)

    def _scan_connections(self) -> None:
        for kind, payload in _scan_records(self.path, self.report):
            if kind == "conn":
                conn_id, topic, msgtype, definition = payload
                self._connections.setdefault(
                    conn_id, _Connection(conn_id, topic, ros_type_name(msgtype), definition)
                )
            else:
                conn_id, timestamp, _ = payload
                if conn_id in self._connections:
                    self._connections[conn_id].saw(timestamp / 1e9)
        # The scan's damage is reported again when messages are read.
        self.report.damage = None


def _indexed_connections(reader: Any) -> dict[Any, _Connection]:
    """Connections with counts and spans from rosbags' index of an intact bag."""
    connections = {}
    for conn in reader.connections:
        times = [entry.time for entry in reader.indexes.get(conn.id, [])]
        connections[conn] = _Connection(
            conn,
            conn.topic,
            ros_type_name(conn.msgtype),
            conn.msgdef.data,
            len(times),
            min(times) / 1e9 if times else None,
            max(times) / 1e9 if times else None,
        )
    return connections


def _indexed_messages(
    path: Path, chunk_infos: Any, by_id: dict[int, Any]
) -> Iterator[tuple[Any, int, bytes]]:
    """Messages of the wanted connections (by id), one indexed chunk at a time.

    Chunks are read once each, in file order, skipping those without a
    wanted connection. (rosbags' own reader merges by time and re-reads a
    chunk for every switch between overlapping chunks.)
    """
    with path.open("rb") as stream:
        for info in chunk_infos:
            if by_id.keys().isdisjoint(info.connection_counts):
                continue
            stream.seek(info.pos)
            record = _read_record(stream)
            if record is None:
                msg = "the file ends where the index says a chunk starts"
                raise EOFError(msg)
            for kind, payload in _records(BytesIO(_chunk_data(*record))):
                if kind == "msg" and payload[0] in by_id:
                    yield by_id[payload[0]], payload[1], payload[2]


def _read_header(data: bytes) -> dict[str, bytes]:
    fields: dict[str, bytes] = {}
    pos = 0
    while pos + 4 <= len(data):
        (length,) = struct.unpack_from("<I", data, pos)
        pos += 4
        name, _, value = data[pos : pos + length].partition(b"=")
        fields[name.decode("ascii", errors="replace")] = value
        pos += length
    return fields


_CUT = "the file ends in the middle of a record"


def _read_record(stream: BinaryIO) -> tuple[dict[str, bytes], bytes, bool] | None:
    """The next record: its header fields, its data and whether the data is complete."""
    head = stream.read(4)
    if not head:
        return None
    if len(head) < 4:
        raise EOFError(_CUT)
    (header_length,) = struct.unpack("<I", head)
    header = stream.read(header_length)
    size = stream.read(4)
    if len(header) < header_length or len(size) < 4:
        raise EOFError(_CUT)
    (data_length,) = struct.unpack("<I", size)
    data = stream.read(data_length)
    return _read_header(header), data, len(data) == data_length


def _chunk_data(header: dict[str, bytes], data: bytes, complete: bool = True) -> bytes:
    """The records of a chunk, decompressed (as far as a cut chunk allows)."""
    compression = header.get("compression", b"none").decode()
    if not complete:
        return decompress_prefix(data, compression)
    return decompress(data, compression)


def _records(stream: BinaryIO) -> Iterator[tuple[str, Any]]:
    """Connections and messages in stream order; a chunk cut by the end of the file gives
    the messages of its complete compression blocks before the damage is raised."""
    while (record := _read_record(stream)) is not None:
        header, data, complete = record
        op = header.get("op", b"\x00")[0]
        if op == _OP_CHUNK:
            yield from _records(BytesIO(_chunk_data(header, data, complete)))
        elif not complete:
            raise EOFError(_CUT)
        elif op == _OP_CONNECTION:
            fields = _read_header(data)
            (conn_id,) = struct.unpack("<I", header["conn"])
            topic = header.get("topic", fields.get("topic", b"")).decode()
            yield (
                "conn",
                (
                    conn_id,
                    topic,
                    fields.get("type", b"").decode(),
                    fields.get("message_definition", b"").decode(errors="replace"),
                ),
            )
        elif op == _OP_MSG_DATA:
            (conn_id,) = struct.unpack("<I", header["conn"])
            sec, nsec = struct.unpack("<II", header["time"])
            yield "msg", (conn_id, sec * 1_000_000_000 + nsec, data)
        if not complete:
            raise EOFError("the file ends in the middle of a chunk")


def _scan_records(path: Path, report: ReadReport) -> Iterator[tuple[str, Any]]:
    """Connections and messages of a bag in file order, ignoring its index."""
    with path.open("rb") as stream:
        stream.readline()
        yield from until_damage(_records(stream), report)
