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

import numpy as np
from rosbags.rosbag1 import Reader

from ..errors import RecordingError
from .base import (
    Block,
    Codec,
    ConnectionInfo,
    ConnectionStats,
    Message,
    ReadReport,
    TopicStats,
    bytes_left,
    decoded_messages,
    definition_problem,
    gathered,
    ros_type_name,
    topics_from_connections,
    until_damage,
)
from .codecs import decompress, decompress_prefix
from .columns import gather
from .typesys import codec_for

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
        self._reader: Any = None
        self._open_problem: str | None = None
        self._connections: dict[Any, _Connection] = {}
        try:
            # rosbags trusts every length in the index (a damaged one asks it for gigabytes):
            # the index is checked to fit in the file first.
            _check_index(path)
            reader = Reader(path)
            reader.open()
            try:
                _check_entries(reader)
            except ValueError:
                reader.close()
                raise
        except Exception as err:  # noqa: BLE001 - rosbags raises its own, struct.error, and asserts on a damaged index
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
                c.topic, c.msgtype, c.count, c.first, c.last, definition_problem(c.codec), "ros1"
            )
            for c in self._connections.values()
        )

    def container(self) -> dict[str, str]:
        """Chunk count and compression, from the index (unknown without one)."""
        if self._reader is None:
            return {"index": "missing or damaged"}
        infos = self._reader.chunk_infos
        facts = {"chunks": str(len(infos))}
        if infos:
            with self.path.open("rb") as stream:
                stream.seek(infos[0].pos)
                head = _record_header(stream)  # the header only: not the chunk's megabyte
            if head is not None:
                facts["compression"] = head[0].get("compression", b"none").decode(errors="replace")
        return facts

    def messages(self, topics: Collection[str]) -> Iterator[Message]:
        """Decode the messages of ``topics`` one by one; damage ends the iteration early."""
        return decoded_messages(self.blocks(topics), self.report)

    def blocks(self, topics: Collection[str]) -> Iterator[Block]:
        """The raw messages of ``topics``, a block per connection and chunk."""
        wanted = {key: conn for key, conn in self._connections.items() if conn.topic in topics}
        if not wanted:
            return
        if self._reader is None:
            records = _scan_records(self.path, self.report)
            raw = (p for kind, p in records if kind == "msg" and p[0] in wanted)
            yield from gathered(raw, lambda key: wanted[key].info)
            self.report.damage = self._scan_damage(self.report.damage)
            return
        blocks = _indexed_blocks(self.path, self._reader, wanted)
        yield from until_damage(blocks, self.report)

    def _scan_damage(self, found: str | None) -> str:
        """What the walk over the records met: no index, and the damage that ended it."""
        read = sum(c.count for c in self._connections.values())
        return f"{self._open_problem}: read record by record, {read} messages" + (
            f", until {found}" if found else ""
        )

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
        # Said at once, whether or not any topic is read later (lira topics may read none),
        # with the span the walk covered; reading the messages says it again.
        self.report.damage = self._scan_damage(self.report.damage)
        for conn in self._connections.values():
            if conn.first is not None and conn.last is not None:
                self.report.saw(conn.first)
                self.report.saw(conn.last)


def _check_index(path: Path) -> None:
    """Raise unless the bag header, the index records and each chunk's index data fit in the file."""
    with path.open("rb") as stream:
        stream.readline()
        record = _read_record(stream)
        if record is None or not record[2]:
            raise EOFError(_CUT)
        header = record[0]
        try:
            (index_pos,) = struct.unpack("<Q", header["index_pos"])
            (conn_count,) = struct.unpack("<I", header["conn_count"])
            (chunk_count,) = struct.unpack("<I", header["chunk_count"])
        except (KeyError, struct.error):
            msg = "the bag header is damaged"
            raise ValueError(msg) from None
        if index_pos == 0:
            msg = "not indexed"
            raise ValueError(msg)
        stream.seek(index_pos)
        chunk_positions = []
        for _ in range(conn_count + chunk_count):
            record = _read_record(stream)
            if record is None or not record[2]:
                raise EOFError(_CUT)
            if record[0].get("op", b"\x00")[0] == 0x06 and "chunk_pos" in record[0]:
                count = len(record[1]) // 8
                chunk_positions.append((struct.unpack("<Q", record[0]["chunk_pos"])[0], count))
        for position, connections in chunk_positions:
            stream.seek(position)
            _read_record(stream)  # the chunk itself; its data is skipped by the read
            for _ in range(connections):
                index = _read_record(stream)
                if index is None or not index[2]:
                    raise EOFError(_CUT)
                entries = index[0].get("count", b"")
                if len(entries) != 4 or struct.unpack("<I", entries)[0] * 12 != len(index[1]):
                    msg = "an index record does not match its count"
                    raise ValueError(msg)


def _check_entries(reader: Any) -> None:
    """Raise unless every index entry lies in its chunk's time span and the counts agree.

    Nothing checksums a bag's index: a damaged time in it would show a topic
    spanning decades, a damaged count a topic with messages it does not have.
    """
    spans = {info.pos: (info.start_time, info.end_time) for info in reader.chunk_infos}
    counts: dict[tuple[int, int], int] = {}
    for conn_id, entries in reader.indexes.items():
        for entry in entries:
            span = spans.get(entry.chunk_pos)
            if span is None or not span[0] <= entry.time <= span[1]:
                msg = "an index entry lies outside its chunk's time span"
                raise ValueError(msg)
            key = (entry.chunk_pos, conn_id)
            counts[key] = counts.get(key, 0) + 1
    for info in reader.chunk_infos:
        for conn_id, count in info.connection_counts.items():
            if counts.get((info.pos, conn_id), 0) != count:
                msg = "a chunk's message count does not match its index"
                raise ValueError(msg)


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


def _indexed_blocks(path: Path, reader: Any, wanted: dict[Any, _Connection]) -> Iterator[Block]:
    """Blocks of the wanted connections, each indexed chunk read and decompressed once.

    The bag's index says where every message lies in its chunk, so a chunk's
    messages are located with numpy; chunks without a wanted connection are not
    read. A chunk whose records disagree with the index is walked record by record.
    """
    entries = {key: _index_entries(reader.indexes.get(key.id, [])) for key in wanted}
    with path.open("rb") as stream:
        for ordinal, info in enumerate(reader.chunk_infos):
            keys = [key for key in wanted if key.id in info.connection_counts]
            if not keys:
                continue
            stream.seek(info.pos)
            record = _read_record(stream)
            if record is None:
                msg = "the file ends where the index says a chunk starts"
                raise EOFError(msg)
            data = _chunk_data(*record)
            located = [_locate(data, *entries[key], info.pos) for key in keys]
            if any(found is None for found in located):
                records = _records(BytesIO(data))
                raw = (p for kind, p in records if kind == "msg" and p[0] in {k.id for k in keys})
                by_id = {key.id: key for key in keys}
                yield from gathered(
                    ((by_id[c], t, d) for c, t, d in raw),
                    lambda key: wanted[key].info,
                    first=ordinal << 32,
                )
                continue
            for key, found in zip(keys, located, strict=True):
                if found is not None and len(found[0]):
                    starts, lengths, times, offsets = found
                    order = (ordinal << 32) + offsets
                    conn = wanted[key]
                    yield Block(
                        key,
                        conn.topic,
                        conn.msgtype,
                        conn.codec,
                        data,
                        starts,
                        lengths,
                        times,
                        order,
                    )


def _index_entries(entries: list[Any]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(times, chunk positions, offsets)`` of one connection's index entries."""
    count = len(entries)
    times = np.fromiter((e.time for e in entries), dtype=np.int64, count=count)
    chunks = np.fromiter((e.chunk_pos for e in entries), dtype=np.int64, count=count)
    offsets = np.fromiter((e.offset for e in entries), dtype=np.int64, count=count)
    return times, chunks, offsets


def _locate(
    data: bytes, times: np.ndarray, chunks: np.ndarray, offsets: np.ndarray, chunk_pos: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
    """Where the payloads of ``key``'s messages in this chunk lie, None if the index is off."""
    mine = chunks == chunk_pos
    off = offsets[mine]
    buffer = np.frombuffer(data, dtype=np.uint8)
    size = len(buffer)
    if not len(off):
        return off, off, times[mine], off
    if off.min() < 0 or off.max() + 4 > size:
        return None
    header = off + 4 + gather(buffer, off, "<u4").astype(np.int64)
    if header.max() + 4 > size:
        return None
    lengths = gather(buffer, header, "<u4").astype(np.int64)
    starts = header + 4
    if (starts + lengths).max() > size:
        return None
    return starts, lengths, times[mine], off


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
    head = _record_header(stream)
    if head is None:
        return None
    fields, data_length = head
    data = stream.read(min(data_length, bytes_left(stream)))
    return fields, data, len(data) == data_length


def _record_header(stream: BinaryIO) -> tuple[dict[str, bytes], int] | None:
    """The next record's header fields and data length, leaving the stream at its data."""
    head = stream.read(4)
    if not head:
        return None
    if len(head) < 4:
        raise EOFError(_CUT)
    (header_length,) = struct.unpack("<I", head)
    if header_length > bytes_left(stream):
        raise EOFError(_CUT)  # a damaged length: never allocate what the file cannot hold
    header = stream.read(header_length)
    size = stream.read(4)
    if len(header) < header_length or len(size) < 4:
        raise EOFError(_CUT)
    (data_length,) = struct.unpack("<I", size)
    return _read_header(header), data_length


def _chunk_data(header: dict[str, bytes], data: bytes, complete: bool = True) -> bytes:
    """The records of a chunk, decompressed (as far as a cut chunk allows)."""
    compression = header.get("compression", b"none").decode()
    if not complete:
        return decompress_prefix(data, compression)
    declared = header.get("size")
    size = struct.unpack("<I", declared)[0] if declared is not None and len(declared) == 4 else None
    return decompress(data, compression, size)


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
