"""The records of a ROS1 bag (format 2.0) and its index, read with struct and numpy.

A bag is a version line, a bag header record, chunks (each followed by one
index data record per connection in it) and, at ``index_pos``, the
connection and chunk info records. :func:`read_index` reads the whole index
(a few kilobytes of records per chunk, the chunks' data skipped) and checks
it against itself: nothing checksums a bag, and a damaged length, time or
count would otherwise ask for gigabytes, show a topic spanning decades or
messages it does not have. :func:`scan_records` walks the records themselves,
for a bag without an index or with a damaged one.
"""

from __future__ import annotations

import struct
from collections.abc import Iterator
from dataclasses import dataclass, field
from io import BytesIO
from typing import Any, BinaryIO

import numpy as np

from .base import ReadReport, bytes_left, until_damage
from .codecs import decompress, decompress_prefix
from .signatures import ROSBAG1_MAGIC

MAGIC = ROSBAG1_MAGIC

_OP_MSG_DATA = 0x02
_OP_BAG_HEADER = 0x03
_OP_INDEX_DATA = 0x04
_OP_CHUNK = 0x05
_OP_CHUNK_INFO = 0x06
_OP_CONNECTION = 0x07

CUT = "the file ends in the middle of a record"

#: One index data entry: the message's time and its offset in the decompressed chunk.
_ENTRY = np.dtype([("sec", "<u4"), ("nsec", "<u4"), ("offset", "<u4")])


@dataclass
class ChunkInfo:
    """Where a chunk lies, the time span it covers and its messages per connection.

    Attributes:
        entries: Each connection's messages in the chunk: their times (ns) and
            their offsets in the decompressed chunk, from its index data records.
        header: The chunk record's header fields (its compression and size).
        data_pos: Where the chunk's (compressed) records start in the file.
        data_length: How many bytes of them the record declares.
    """

    pos: int
    start: int
    end: int
    counts: dict[int, int]
    entries: dict[int, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    header: dict[str, bytes] = field(default_factory=dict)
    data_pos: int = 0
    data_length: int = 0

    @property
    def compression(self) -> str:
        """The chunk's compression, as the bag names it (``none``, ``lz4``, ``bz2``)."""
        return self.header.get("compression", b"none").decode(errors="replace")


@dataclass
class BagIndex:
    """Everything the index of an intact bag says.

    Attributes:
        connections: ``(id, topic, type, definition)`` of each connection, in index order.
        chunks: The chunk infos, in file order, with their index entries.
        spans: ``(count, first, last)`` time in ns of every connection with messages.
    """

    connections: list[tuple[int, str, str, str]]
    chunks: list[ChunkInfo]
    spans: dict[int, tuple[int, int, int]] = field(default_factory=dict)


def read_header(data: bytes) -> dict[str, bytes]:
    """The ``name=value`` fields of a record header."""
    fields: dict[str, bytes] = {}
    pos = 0
    while pos + 4 <= len(data):
        (length,) = struct.unpack_from("<I", data, pos)
        pos += 4
        name, _, value = data[pos : pos + length].partition(b"=")
        fields[name.decode("ascii", errors="replace")] = value
        pos += length
    return fields


def read_record(
    stream: BinaryIO, file_size: int | None = None
) -> tuple[dict[str, bytes], bytes, bool] | None:
    """The next record: its header fields, its data and whether the data is complete.

    ``file_size`` is the file's size, if known (else it is asked for each time).
    """
    head = record_header(stream, file_size)
    if head is None:
        return None
    fields, data_length = head
    data = stream.read(min(data_length, _left(stream, file_size)))
    return fields, data, len(data) == data_length


def _left(stream: BinaryIO, file_size: int | None) -> int:
    """Bytes from the position to the end of the file (of ``file_size``, when known)."""
    return bytes_left(stream) if file_size is None else file_size - stream.tell()


def record_header(
    stream: BinaryIO, file_size: int | None = None
) -> tuple[dict[str, bytes], int] | None:
    """The next record's header fields and data length, leaving the stream at its data."""
    head = stream.read(4)
    if not head:
        return None
    if len(head) < 4:
        raise EOFError(CUT)
    (header_length,) = struct.unpack("<I", head)
    if header_length > _left(stream, file_size):
        raise EOFError(CUT)  # a damaged length: never allocate what the file cannot hold
    header = stream.read(header_length)
    size = stream.read(4)
    if len(header) < header_length or len(size) < 4:
        raise EOFError(CUT)
    (data_length,) = struct.unpack("<I", size)
    return read_header(header), data_length


def _op(fields: dict[str, bytes]) -> int:
    """A record's opcode (0, which no record has, when the field is missing or empty)."""
    return (fields.get("op") or b"\x00")[0]


def _numbers(fields: dict[str, bytes], name: str, code: str) -> tuple[int, ...]:
    value = fields.get(name)
    if value is None or len(value) != struct.calcsize(code):
        msg = f"a record's {name} field is missing or damaged"
        raise ValueError(msg)
    return tuple(struct.unpack(code, value))


def _number(fields: dict[str, bytes], name: str, code: str) -> int:
    return _numbers(fields, name, code)[0]


def _time(fields: dict[str, bytes], name: str) -> int:
    sec, nsec = _numbers(fields, name, "<II")
    return sec * 1_000_000_000 + nsec


def connection(fields: dict[str, bytes], data: bytes) -> tuple[int, str, str, str]:
    """``(id, topic, type, definition)`` of a connection record."""
    inner = read_header(data)
    topic = fields.get("topic", inner.get("topic", b"")).decode()
    return (
        _number(fields, "conn", "<I"),
        topic,
        inner.get("type", b"").decode(),
        inner.get("message_definition", b"").decode(errors="replace"),
    )


def read_index(stream: BinaryIO) -> BagIndex:
    """The index of the bag open in ``stream`` (binary, at any position).

    Raises:
        ValueError: The bag is not indexed (the message says so), or its index
            does not agree with itself or with the chunks it points to.
        EOFError: The index runs past the end of the file.
    """
    stream.seek(0)
    stream.readline()
    record = read_record(stream)
    if record is None or not record[2]:
        raise EOFError(CUT)
    header = record[0]
    if _op(header) != _OP_BAG_HEADER:
        msg = "the bag header is damaged"
        raise ValueError(msg)
    index_pos = _number(header, "index_pos", "<Q")
    conn_count = _number(header, "conn_count", "<I")
    chunk_count = _number(header, "chunk_count", "<I")
    if index_pos == 0:
        msg = "not indexed"
        raise ValueError(msg)
    size = stream.seek(0, 2)
    stream.seek(index_pos)
    index = BagIndex([], [])
    for _ in range(conn_count + chunk_count):
        record = read_record(stream, size)
        if record is None or not record[2]:
            raise EOFError(CUT)
        fields, data, _ = record
        if _op(fields) == _OP_CONNECTION:
            index.connections.append(connection(fields, data))
        elif _op(fields) == _OP_CHUNK_INFO:
            pairs = np.frombuffer(data, "<u4", len(data) // 8 * 2).reshape(-1, 2)
            counts = dict(zip(pairs[:, 0].tolist(), pairs[:, 1].tolist(), strict=True))
            pos = _number(fields, "chunk_pos", "<Q")
            index.chunks.append(
                ChunkInfo(pos, _time(fields, "start_time"), _time(fields, "end_time"), counts)
            )
        else:
            msg = "the index holds a record that is neither a connection nor a chunk info"
            raise ValueError(msg)
    index.chunks.sort(key=lambda info: info.pos)
    index.spans = _read_entries(stream, index.chunks, {c[0] for c in index.connections}, size)
    return index


def _read_entries(
    stream: BinaryIO, chunks: list[ChunkInfo], known: set[int], size: int
) -> dict[int, tuple[int, int, int]]:
    """The index data records after each chunk, checked against its chunk info, as arrays."""
    owners: list[tuple[ChunkInfo, int]] = []
    data: list[bytes] = []
    for info in chunks:
        stream.seek(info.pos)
        head = record_header(stream, size)
        if head is None or _op(head[0]) != _OP_CHUNK or head[1] > size - stream.tell():
            raise EOFError(CUT)
        info.header, info.data_pos, info.data_length = head[0], stream.tell(), head[1]
        stream.seek(head[1], 1)  # the chunk's data is read later, only if needed
        seen: set[int] = set()
        for _ in range(len(info.counts)):
            record = read_record(stream, size)
            if record is None or not record[2]:
                raise EOFError(CUT)
            fields, entries, _ = record
            conn, count = _number(fields, "conn", "<I"), _number(fields, "count", "<I")
            if _op(fields) != _OP_INDEX_DATA or count * 12 != len(entries):
                msg = "an index record does not match its count"
                raise ValueError(msg)
            if conn not in known or info.counts.get(conn) != count or conn in seen:
                msg = "a chunk's message count does not match its index"
                raise ValueError(msg)
            seen.add(conn)
            owners.append((info, conn))
            data.append(entries)
    if not data:
        return {}
    every = np.frombuffer(b"".join(data), _ENTRY)
    times = every["sec"].astype(np.int64) * 1_000_000_000 + every["nsec"]
    offsets = every["offset"].astype(np.int64)
    counts = np.array([len(d) // 12 for d in data])
    spans = np.array([(info.start, info.end) for info, _ in owners], dtype=np.int64).reshape(-1, 2)
    if (
        not (np.repeat(spans[:, 0], counts) <= times).all()
        or not (times <= np.repeat(spans[:, 1], counts)).all()
    ):
        msg = "an index entry lies outside its chunk's time span"
        raise ValueError(msg)
    bounds = np.concatenate([[0], np.cumsum(counts)])
    for (info, conn), start, end in zip(owners, bounds.tolist(), bounds[1:].tolist(), strict=False):
        info.entries[conn] = (times[start:end], offsets[start:end])
    return _spans(np.array([conn for _, conn in owners]), counts, bounds, times)


def _spans(
    conns: np.ndarray, counts: np.ndarray, bounds: np.ndarray, times: np.ndarray
) -> dict[int, tuple[int, int, int]]:
    """``(count, first, last)`` per connection, from the index records' connections and times."""
    full = counts > 0
    conns, counts, starts = conns[full], counts[full], bounds[:-1][full]
    ids, which = np.unique(conns, return_inverse=True)
    total = np.bincount(which, weights=counts, minlength=len(ids)).astype(np.int64)
    first = np.full(len(ids), np.iinfo(np.int64).max)
    last = np.full(len(ids), np.iinfo(np.int64).min)
    np.minimum.at(first, which, np.minimum.reduceat(times, starts))
    np.maximum.at(last, which, np.maximum.reduceat(times, starts))
    return {
        int(conn): (int(n), int(lo), int(hi))
        for conn, n, lo, hi in zip(
            ids.tolist(), total.tolist(), first.tolist(), last.tolist(), strict=True
        )
    }


def chunk_data(header: dict[str, bytes], data: bytes, complete: bool = True) -> bytes:
    """The records of a chunk, decompressed (as far as a cut chunk allows)."""
    compression = header.get("compression", b"none").decode()
    if not complete:
        return decompress_prefix(data, compression)
    return decompress(data, compression, declared_size(header))


def declared_size(header: dict[str, bytes]) -> int | None:
    """The uncompressed size a chunk record's header declares, if it does."""
    size = header.get("size")
    return struct.unpack("<I", size)[0] if size is not None and len(size) == 4 else None


def records(stream: BinaryIO) -> Iterator[tuple[str, Any]]:
    """Connections and messages in stream order; a chunk cut by the end of the file gives
    the messages of its complete compression blocks before the damage is raised."""
    while (record := read_record(stream)) is not None:
        header, data, complete = record
        op = _op(header)
        if op == _OP_CHUNK:
            yield from records(BytesIO(chunk_data(header, data, complete)))
        elif not complete:
            raise EOFError(CUT)
        elif op == _OP_CONNECTION:
            yield "conn", connection(header, data)
        elif op == _OP_MSG_DATA:
            (conn_id,) = struct.unpack("<I", header["conn"])
            sec, nsec = struct.unpack("<II", header["time"])
            yield "msg", (conn_id, sec * 1_000_000_000 + nsec, data)
        if not complete:
            raise EOFError("the file ends in the middle of a chunk")


def scan_records(stream: BinaryIO, report: ReadReport) -> Iterator[tuple[str, Any]]:
    """Connections and messages of a bag in file order, ignoring its index."""
    stream.seek(0)
    stream.readline()
    yield from until_damage(records(stream), report)
