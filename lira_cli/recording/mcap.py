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
from collections.abc import Callable, Collection, Iterator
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
    ConnectionStats,
    Decoding,
    DefinitionError,
    Message,
    ReadReport,
    TopicStats,
    definition_problem,
    ros_type_name,
    topics_from_connections,
    until_damage,
)
from .codecs import decompress, decompress_prefix
from .typesys import DefinitionFormat, make_decoder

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


def _decoder_for(info: _ChannelInfo) -> tuple[Callable[[bytes | memoryview], Any], str | None]:
    """Decoder for one channel and an optional note; raises DefinitionError."""
    encoding = info.channel.message_encoding
    schema = info.schema
    if encoding == "json":
        return _json_decode, None
    if encoding not in ("cdr", "ros1"):
        msg = f"message encoding {encoding!r} is not supported (lira reads cdr, ros1 and json)"
        raise DefinitionError(msg)
    if schema is None or not schema.name:
        msg = "the channel has no schema, so its message type is unknown"
        raise DefinitionError(msg)
    fmt: DefinitionFormat = _SCHEMA_FORMATS.get(schema.encoding, "")
    text = schema.data.decode("utf-8", errors="replace") if fmt else ""
    return make_decoder(schema.name, "ros1" if encoding == "ros1" else "cdr", fmt, text)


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
        try:
            summary = self._reader.get_summary()
        except Exception:  # noqa: BLE001 - a cut file ends in garbage; it is then read linearly
            return None
        if summary is None or not summary.chunk_indexes:
            return None
        return summary

    def close(self) -> None:
        """Close the file."""
        self._file.close()

    # -- topics ----------------------------------------------------------

    def _channel_infos(self) -> dict[int, _ChannelInfo]:
        if self._channels is None:
            self._channels = (
                _summary_channels(self._summary, self._file)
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
                definition_problem(partial(_decoder_for, info)),
            )
            for info in self._channel_infos().values()
        )

    # -- messages --------------------------------------------------------

    def messages(self, topics: Collection[str]) -> Iterator[Message]:
        """Decode the messages of ``topics`` in file order; damage ends early."""
        infos = self._channel_infos()
        decoding = Decoding(self.report)
        for channel_id, log_time, data in self._raw_messages(set(topics)):
            info = infos.get(channel_id)
            if info is None:
                continue
            topic = info.channel.topic
            decoder = decoding.decoder(channel_id, topic, info.msgtype, partial(_decoder_for, info))
            if decoder is not None and (
                message := decoding.decode(decoder, data, topic, info.msgtype, log_time)
            ):
                yield message

    def _raw_messages(self, wanted: set[str]) -> Iterator[tuple[int, int, bytes]]:
        infos = self._channel_infos()
        wanted_ids = {cid for cid, i in infos.items() if i.channel.topic in wanted}
        # Without a summary the file is walked record by record; a chunk cut short by
        # the end of the file, as a killed recorder leaves its last one, still gives
        # the messages of its complete compression blocks.
        records = (
            until_damage(_walk(self._file), self.report)
            if self._summary is None
            else until_damage(_indexed(self._file, self._summary, wanted_ids), self.report)
        )
        for record in records:
            if isinstance(record, McapMessage) and record.channel_id in wanted_ids:
                yield record.channel_id, record.log_time, record.data


def _summary_channels(summary: Any, stream: BinaryIO) -> dict[int, _ChannelInfo]:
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
    for cid, (first, last) in _index_spans(summary, stream).items():
        if cid in infos:
            infos[cid].first, infos[cid].last = first, last
    return infos


def _index_spans(summary: Any, stream: BinaryIO) -> dict[int, tuple[float, float]]:
    """First and last log time per channel, from the message indexes (no decompression)."""
    spans: dict[int, list[int]] = {}
    for chunk_index in summary.chunk_indexes:
        offsets = chunk_index.message_index_offsets
        if not offsets:
            continue
        stream.seek(min(offsets.values()))
        block = stream.read(chunk_index.message_index_length)
        pos = 0
        while pos + 9 <= len(block):
            opcode, length = struct.unpack_from("<BQ", block, pos)
            body = pos + 9
            if opcode == Opcode.MESSAGE_INDEX and length >= 6:
                channel_id, records_length = struct.unpack_from("<HI", block, body)
                raw = block[body + 6 : body + 6 + records_length]
                if len(raw) >= 16:
                    times = np.frombuffer(raw[: len(raw) // 16 * 16], dtype="<u8")[::2]
                    lo, hi = int(times.min()), int(times.max())
                    span = spans.setdefault(channel_id, [lo, hi])
                    span[0], span[1] = min(span[0], lo), max(span[1], hi)
            pos = body + length
    return {cid: (lo / 1e9, hi / 1e9) for cid, (lo, hi) in spans.items()}


def _scanned_channels(records: Iterator[Any]) -> dict[int, _ChannelInfo]:
    """Channels with counts and spans from a walk over every record (no summary)."""
    schemas: dict[int, Schema] = {}
    infos: dict[int, _ChannelInfo] = {}
    for record in records:
        if isinstance(record, Schema):
            schemas[record.id] = record
        elif isinstance(record, Channel):
            infos[record.id] = _ChannelInfo(record, schemas.get(record.schema_id), 0)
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
    body = stream.read(length)
    return offset, opcode, body, len(body) == length


def _chunk_records(offset: int, body: bytes, complete: bool) -> Iterator[Any]:
    """The records of a chunk; a chunk cut by the end of the file gives its complete blocks."""
    # start, end, uncompressed size and CRC, then the compression name and the records.
    (name_length,) = struct.unpack_from("<I", body, 28) if len(body) >= 32 else (None,)
    if name_length is None or len(body) < 32 + name_length + 8:
        msg = f"the file ends in the middle of a chunk at byte {offset}"
        raise _DamageError(msg)
    compression = body[32 : 32 + name_length].decode()
    records = body[32 + name_length + 8 :]
    if complete:
        (uncompressed_size,) = struct.unpack_from("<Q", body, 16)
        data = decompress(records, compression, uncompressed_size)
        (crc,) = struct.unpack_from("<I", body, 24)
        if crc and zlib.crc32(data) != crc:
            msg = f"the chunk at byte {offset} is corrupt (its CRC does not match)"
            raise _DamageError(msg)
    else:
        data = decompress_prefix(records, compression)
    yield from _inner_records(data)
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


def _indexed(stream: BinaryIO, summary: Any, wanted: set[int]) -> Iterator[McapMessage]:
    """Messages of ``wanted`` channels, one indexed chunk at a time, in file order.

    Chunks without a wanted channel are not read. (The mcap reader's own
    unordered iteration decompresses every chunk before it yields a message.)
    """
    for chunk in sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset):
        if chunk.message_index_offsets and wanted.isdisjoint(chunk.message_index_offsets):
            continue
        stream.seek(chunk.chunk_start_offset)
        record = _read_record(stream)
        if record is None or record[1] != Opcode.CHUNK:
            msg = f"the index points to byte {chunk.chunk_start_offset}, where there is no chunk"
            raise _DamageError(msg)
        for message in _chunk_records(record[0], record[2], record[3]):
            if isinstance(message, McapMessage) and message.channel_id in wanted:
                yield message
