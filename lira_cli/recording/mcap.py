"""Plain MCAP files: ROS2 (cdr), ROS1 (ros1) and JSON channels.

The only reader module that imports the ``mcap`` library. Messages are decoded from
the schemas stored in the file (see :mod:`.typesys`); a channel whose schema
cannot be used is reported and skipped. A file without a summary section (a
recorder that was killed) or with a damaged chunk is read up to the damage.
"""

from __future__ import annotations

import io
import json
import struct
import zlib
from collections.abc import Collection, Iterable, Iterator
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.reader import SeekingReader
from mcap.records import Channel, Schema
from mcap.records import Message as McapMessage

from ..errors import RecordingError
from .base import (
    Block,
    Codec,
    ConnectionInfo,
    ConnectionStats,
    DefinitionError,
    Message,
    ReadReport,
    TopicStats,
    bytes_left,
    decoded_messages,
    definition_problem,
    format_problem,
    gathered,
    ros_type_name,
    topics_from_connections,
    until_damage,
)
from .codecs import decompress, decompress_prefix
from .columns import gather
from .typesys import DefinitionFormat, make_codec

MAGIC = b"\x89MCAP0\r\n"


def sniff(path: Path, head: bytes) -> bool:
    """An MCAP file starts with its magic bytes."""
    return head.startswith(MAGIC)


_SCHEMA_FORMATS: dict[str, DefinitionFormat] = {
    "ros2msg": "msg",
    "ros1msg": "msg",
    "ros2idl": "idl",
}


def _json_decode(raw: bytes | memoryview) -> Any:
    return json.loads(bytes(raw))


@dataclass
class _ChannelInfo:
    channel: Channel
    schema: Schema | None
    count: int | None = None
    first: float | None = None
    last: float | None = None

    @property
    def msgtype(self) -> str:
        if self.schema is None or not self.schema.name:
            return "(no schema)"
        return ros_type_name(self.schema.name)

    @property
    def info(self) -> ConnectionInfo:
        return self.channel.topic, self.msgtype, partial(_codec_for, self)


def _codec_for(info: _ChannelInfo) -> tuple[Codec, str | None]:
    """Codec of one channel and an optional note; raises DefinitionError."""
    encoding = info.channel.message_encoding
    schema = info.schema
    if encoding == "json":
        return Codec(_json_decode), None
    if encoding not in ("cdr", "ros1"):
        msg = f"message encoding {encoding!r} is not supported (lira reads cdr, ros1 and json)"
        raise DefinitionError(msg)
    if schema is None or not schema.name:
        msg = "the channel has no schema, so its message type is unknown"
        raise DefinitionError(msg)
    fmt: DefinitionFormat = _SCHEMA_FORMATS.get(schema.encoding, "")
    text = schema.data.decode("utf-8", errors="replace") if fmt else ""
    return make_codec(schema.name, "ros1" if encoding == "ros1" else "cdr", fmt, text)


class McapRecording:
    """An MCAP file opened for reading.

    Raises:
        RecordingError: The file is not an MCAP file.
    """

    format_name = "MCAP"

    def __init__(self, path: Path) -> None:
        self.path = path
        self.report = ReadReport()
        self._file: BinaryIO = path.open("rb")
        if self._file.read(len(MAGIC)) != MAGIC:
            self._file.close()
            msg = f"{path}: not an MCAP file (bad magic bytes)"
            raise RecordingError(msg)
        self._file.seek(0)
        self._reader = SeekingReader(self._file)
        self._summary = self._read_summary()
        self._channels: dict[int, _ChannelInfo] | None = None

    def _read_summary(self) -> Any:
        """The summary section, None when the file must be read record by record (and why, in the report)."""
        linear = "it was read record by record"
        problem = _summary_crc_problem(self._file)
        if problem is not None:
            self.report.remarks.append(f"{problem}; {linear}")
            return None
        try:
            summary = self._reader.get_summary()
        except Exception as err:  # noqa: BLE001 - a cut file ends in garbage; it is then read linearly
            self.report.remarks.append(
                f"its summary section cannot be read ({format_problem(err)}: a cut or damaged file); {linear}"
            )
            return None
        if summary is None:
            self.report.remarks.append(
                f"it has no summary section (a recorder that was stopped early?); {linear}"
            )
            return None
        return summary if summary.chunk_indexes else None

    def close(self) -> None:
        """Close the file."""
        self._file.close()

    # -- topics ----------------------------------------------------------

    def _channel_infos(self) -> dict[int, _ChannelInfo]:
        if self._channels is None:
            self._channels = (
                _summary_channels(self._summary, self._file, self.report.remarks)
                if self._summary is not None
                else _scanned_channels(until_damage(_walk(self._file), self.report))
            )
        return self._channels

    def topics(self) -> list[TopicStats]:
        """Every topic with its types, counts and time span."""
        return topics_from_connections(
            ConnectionStats(
                info.channel.topic,
                info.msgtype,
                info.count,
                info.first,
                info.last,
                definition_problem(partial(_codec_for, info)),
                info.channel.message_encoding,
            )
            for info in self._channel_infos().values()
        )

    def container(self) -> dict[str, str]:
        """Chunk count and compression (from the summary), the profile and writing library."""
        facts: dict[str, str] = {}
        summary = self._summary
        if summary is not None:
            chunks = summary.chunk_indexes
            facts["chunks"] = str(len(chunks))
            names = sorted({c.compression or "none" for c in chunks})
            facts["compression"] = ", ".join(names) if names else "none"
        # The header record, read here: the mcap library would allocate whatever its
        # length field says, and a damaged one says gigabytes.
        self._file.seek(len(MAGIC))
        try:
            record = _read_record(self._file)
        except _DamageError:  # a file cut inside its header: the read says how it is damaged
            return facts
        if record is None or record[1] != Opcode.HEADER or not record[3]:
            return facts
        body, pos = record[2], 0
        for name in ("profile", "library"):
            if pos + 4 > len(body):
                break
            (size,) = struct.unpack_from("<I", body, pos)
            value = body[pos + 4 : pos + 4 + size].decode(errors="replace")
            pos += 4 + size
            if value:
                facts[name] = value
        return facts

    # -- messages --------------------------------------------------------

    def messages(self, topics: Collection[str]) -> Iterator[Message]:
        """Decode the messages of ``topics`` one by one; damage ends early."""
        return decoded_messages(self.blocks(topics), self.report)

    def blocks(self, topics: Collection[str]) -> Iterator[Block]:
        """The raw messages of ``topics``, a block per channel and chunk."""
        infos = self._channel_infos()
        wanted = {cid: info for cid, info in infos.items() if info.channel.topic in topics}
        if not wanted:
            return
        if self._summary is None:
            # Without a summary the file is walked record by record; a chunk cut short by
            # the end of the file, as a killed recorder leaves its last one, still gives
            # the messages of its complete compression blocks.
            records = until_damage(_walk(self._file), self.report)
            yield from gathered(_messages_of(records, wanted), lambda cid: wanted[cid].info)
            return
        blocks = _indexed_blocks(self._file, self._summary, wanted)
        yield from until_damage(blocks, self.report)


def _messages_of(
    records: Iterable[Any], wanted: Collection[int]
) -> Iterator[tuple[int, int, bytes]]:
    for record in records:
        if isinstance(record, McapMessage) and record.channel_id in wanted:
            yield record.channel_id, record.log_time, record.data


def _summary_crc_problem(stream: BinaryIO) -> str | None:
    """Why the summary section does not match its CRC in the footer, None when it does (or has none)."""
    stream.seek(0, 2)
    size = stream.tell()
    footer = 9 + 20 + len(MAGIC)
    if size < len(MAGIC) + footer:
        return None
    stream.seek(size - footer)
    tail = stream.read(footer)
    opcode, length, summary_start, _, crc = struct.unpack_from("<BQQQI", tail)
    if opcode != Opcode.FOOTER or length != 20 or tail[-len(MAGIC) :] != MAGIC:
        return None  # no intact footer: reading the summary fails and says so
    if crc == 0 or summary_start == 0 or summary_start > size - footer:
        return None
    stream.seek(summary_start)
    covered = stream.read(size - len(MAGIC) - 4 - summary_start)
    if zlib.crc32(covered) != crc:
        return "its summary section does not match its CRC (damaged)"
    return None


def _summary_channels(
    summary: Any, stream: BinaryIO, remarks: list[str]
) -> dict[int, _ChannelInfo]:
    """Channels with counts from the summary and time spans from the message indexes."""
    counts = summary.statistics.channel_message_counts if summary.statistics else {}
    infos = {
        cid: _ChannelInfo(
            channel,
            summary.schemas.get(channel.schema_id),
            counts.get(cid, 0) if summary.statistics else None,
        )
        for cid, channel in summary.channels.items()
    }
    for cid, (first, last) in _index_spans(summary, stream, remarks).items():
        if cid in infos:
            infos[cid].first, infos[cid].last = first, last
    return infos


def _message_indexes(stream: BinaryIO, chunk_index: Any) -> dict[int, np.ndarray]:
    """Per channel, the ``(n, 2)`` log times and offsets of a chunk's messages (no decompression)."""
    offsets = chunk_index.message_index_offsets
    if not offsets:
        return {}
    stream.seek(min(offsets.values()))
    # A damaged summary may ask for more than the file holds: never allocate that.
    block = stream.read(min(chunk_index.message_index_length, bytes_left(stream)))
    indexes = {}
    pos = 0
    while pos + 9 <= len(block):
        opcode, length = struct.unpack_from("<BQ", block, pos)
        body = pos + 9
        if opcode == Opcode.MESSAGE_INDEX and length >= 6:
            channel_id, records_length = struct.unpack_from("<HI", block, body)
            raw = block[body + 6 : body + 6 + records_length]
            indexes[channel_id] = np.frombuffer(raw[: len(raw) // 16 * 16], dtype="<u8").reshape(
                -1, 2
            )
        pos = body + length
    return indexes


def _index_spans(
    summary: Any, stream: BinaryIO, remarks: list[str]
) -> dict[int, tuple[float, float]]:
    """First and last log time per channel, from the message indexes (no decompression).

    The message indexes lie outside the summary's CRC: a time outside its chunk's
    span (which the summary gives) is damage, said in ``remarks``, and the span is
    kept within the chunk's.
    """
    spans: dict[int, list[int]] = {}
    for chunk_index in summary.chunk_indexes:
        start, end = chunk_index.message_start_time, chunk_index.message_end_time
        for channel_id, entries in _message_indexes(stream, chunk_index).items():
            if len(entries):
                lo, hi = int(entries[:, 0].min()), int(entries[:, 0].max())
                if lo < start or hi > end:
                    remarks.append(
                        f"the message index of the chunk at byte {chunk_index.chunk_start_offset} "
                        "is damaged (times outside its chunk); time spans are from the chunk index"
                    )
                    lo, hi = sorted(min(max(t, start), end) for t in (lo, hi))
                span = spans.setdefault(channel_id, [lo, hi])
                span[0], span[1] = min(span[0], lo), max(span[1], hi)
    return {cid: (lo / 1e9, hi / 1e9) for cid, (lo, hi) in spans.items()}


def _scanned_channels(records: Iterator[Any]) -> dict[int, _ChannelInfo]:
    """Channels with counts and spans from a walk over every record (no summary)."""
    schemas: dict[int, Schema] = {}
    infos: dict[int, _ChannelInfo] = {}
    for record in records:
        if isinstance(record, Schema):
            schemas[record.id] = record
        elif isinstance(record, Channel):
            # The summary section repeats every channel after the data: keep the counts.
            infos.setdefault(record.id, _ChannelInfo(record, schemas.get(record.schema_id), 0))
        elif isinstance(record, McapMessage) and record.channel_id in infos:
            info = infos[record.channel_id]
            t = record.log_time / 1e9
            info.count = (info.count or 0) + 1
            info.first = t if info.first is None else min(info.first, t)
            info.last = t if info.last is None else max(info.last, t)
    return infos


class _DamageError(Exception):
    """Where and how a file stops making sense."""


_LINEAR_RECORDS = frozenset({Opcode.SCHEMA, Opcode.CHANNEL, Opcode.MESSAGE})


def _parse(opcode: int, body: bytes) -> Any:
    stream = ReadDataStream(io.BytesIO(body))
    if opcode == Opcode.SCHEMA:
        return Schema.read(stream)
    if opcode == Opcode.CHANNEL:
        return Channel.read(stream)
    return McapMessage.read(stream, len(body))


def _inner_records(data: bytes) -> Iterator[Any]:
    """Records packed in (the decompressed part of) a chunk; a cut last record is dropped."""
    pos = 0
    while pos + 9 <= len(data):
        opcode, length = struct.unpack_from("<BQ", data, pos)
        end = pos + 9 + length
        if end > len(data):
            return
        if opcode in _LINEAR_RECORDS:
            yield _parse(opcode, data[pos + 9 : end])
        pos = end


def _read_record(stream: BinaryIO) -> tuple[int, int, bytes, bool] | None:
    """``(offset, opcode, body, complete)`` of the next record; None at the end of the file."""
    offset = stream.tell()
    head = stream.read(9)
    if not head:
        return None
    if len(head) < 9:
        msg = f"the file ends in the middle of a record at byte {offset}"
        raise _DamageError(msg)
    opcode, length = struct.unpack("<BQ", head)
    # A damaged length: read what the file holds, never allocate what it cannot.
    body = stream.read(min(length, bytes_left(stream)))
    return offset, opcode, body, len(body) == length


def _chunk_data(offset: int, body: bytes, complete: bool) -> bytes:
    """The records of a chunk, decompressed and checked against its CRC.

    A chunk cut by the end of the file gives its complete compression blocks.
    """
    # start, end, uncompressed size and CRC, then the compression name and the records.
    (name_length,) = struct.unpack_from("<I", body, 28) if len(body) >= 32 else (None,)
    if name_length is None or len(body) < 32 + name_length + 8:
        msg = (
            f"the chunk at byte {offset} is too short to be one ({len(body)} bytes; damaged)"
            if complete
            else f"the file ends in the middle of a chunk at byte {offset}"
        )
        raise _DamageError(msg)
    compression = body[32 : 32 + name_length].decode()
    records = body[32 + name_length + 8 :]
    if not complete:
        return decompress_prefix(records, compression)
    (uncompressed_size,) = struct.unpack_from("<Q", body, 16)
    data = decompress(records, compression, uncompressed_size)
    (crc,) = struct.unpack_from("<I", body, 24)
    if crc and zlib.crc32(data) != crc:
        msg = f"the chunk at byte {offset} is corrupt (its CRC does not match)"
        raise _DamageError(msg)
    return data


def _chunk_records(offset: int, body: bytes, complete: bool) -> Iterator[Any]:
    """The records of a chunk; a chunk cut by the end of the file gives its complete blocks."""
    yield from _inner_records(_chunk_data(offset, body, complete))
    if not complete:
        msg = f"the file ends in the middle of a chunk at byte {offset}"
        raise _DamageError(msg)


def _walk(stream: BinaryIO) -> Iterator[Any]:
    """Every schema, channel and message record of an MCAP stream, chunks opened."""
    stream.seek(len(MAGIC))
    while (record := _read_record(stream)) is not None:
        offset, opcode, body, complete = record
        if opcode == Opcode.FOOTER:
            return
        if opcode == Opcode.CHUNK:
            yield from _chunk_records(offset, body, complete)
        elif not complete:
            msg = f"the file ends in the middle of a record at byte {offset}"
            raise _DamageError(msg)
        elif opcode in _LINEAR_RECORDS:
            yield _parse(opcode, body)
    msg = "the file ends without a footer"
    raise _DamageError(msg)


def _indexed_blocks(
    stream: BinaryIO, summary: Any, wanted: dict[int, _ChannelInfo]
) -> Iterator[Block]:
    """Blocks of the ``wanted`` channels, one indexed chunk at a time, in file order.

    Chunks without a wanted channel are not read, the others are decompressed
    once, and their message indexes locate the payloads with numpy. (The mcap
    reader's own unordered iteration decompresses every chunk before it yields
    a message.) A chunk without message indexes, or whose records disagree
    with them, is walked record by record.
    """
    chunks = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
    for ordinal, chunk in enumerate(chunks):
        offsets = chunk.message_index_offsets
        if offsets and wanted.keys().isdisjoint(offsets):
            continue
        indexes = _message_indexes(stream, chunk)
        stream.seek(chunk.chunk_start_offset)
        record = _read_record(stream)
        if record is None or record[1] != Opcode.CHUNK:
            msg = f"the index points to byte {chunk.chunk_start_offset}, where there is no chunk"
            raise _DamageError(msg)
        offset, _, body, complete = record
        data = _chunk_data(offset, body, complete)
        channels = [cid for cid in wanted if cid in indexes]
        located = [_locate(data, cid, indexes[cid]) for cid in channels] if complete else [None]
        if not offsets or any(found is None for found in located):
            raw = _messages_of(_inner_records(data), wanted)
            yield from gathered(raw, lambda cid: wanted[cid].info, first=ordinal << 32)
            if not complete:
                msg = f"the file ends in the middle of a chunk at byte {offset}"
                raise _DamageError(msg)
            continue
        for cid, found in zip(channels, located, strict=True):
            if found is not None and len(found[0]):
                starts, lengths, times, order = found
                topic, msgtype, build = wanted[cid].info
                yield Block(
                    cid,
                    topic,
                    msgtype,
                    build,
                    data,
                    starts,
                    lengths,
                    times,
                    (ordinal << 32) + order,
                )


def _locate(
    data: bytes, channel_id: int, entries: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
    """Where the payloads of a channel's messages lie in a chunk, None if the index is off.

    A message record is its opcode, its length (8 bytes), the channel id (2),
    the sequence (4), the log and publish times (8 each) and the payload.
    """
    buffer = np.frombuffer(data, dtype=np.uint8)
    if not len(entries):
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty, empty, empty
    offsets = entries[:, 1].astype(np.int64)
    if offsets.min() < 0 or offsets.max() + 31 > len(buffer):
        return None
    lengths = gather(buffer, offsets + 1, "<u8").astype(np.int64)
    channels = gather(buffer, offsets + 9, "<u2")
    if (
        (buffer[offsets] != Opcode.MESSAGE).any()
        or (channels != channel_id).any()
        or (lengths < 22).any()
        or (offsets + 9 + lengths).max() > len(buffer)
    ):
        return None
    times = gather(buffer, offsets + 15, "<u8").astype(np.int64)
    return offsets + 31, lengths - 22, times, offsets
