"""Plain MCAP files: ROS2 (cdr), ROS1 (ros1) and JSON channels.

The only reader module that imports the ``mcap`` library. Messages are decoded from
the schemas stored in the file (see :mod:`.typesys`); a channel whose schema
cannot be used is reported and skipped. A file without a summary section (a
recorder that was killed) or with a damaged chunk is read up to the damage.
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Collection, Iterable, Iterator
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np
from mcap.opcode import Opcode
from mcap.reader import SeekingReader
from mcap.records import Channel, Schema
from mcap.records import Message as McapMessage

from ..errors import RecordingError
from .ahead import read_ahead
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
    format_problem,
    gathered,
    ros_type_name,
    topics_from_connections,
    until_damage,
)
from .columns import gather
from .mcap_walk import MAGIC, DamageError, chunk_data, inner_records, read_record, walk
from .typesys import SCHEMA_FORMATS, DefinitionFormat, codec_for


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
    """Codec of one channel (by its message encoding) and an optional note; raises DefinitionError."""
    schema = info.schema
    fmt: DefinitionFormat = SCHEMA_FORMATS.get(schema.encoding, "") if schema else ""
    text = schema.data.decode("utf-8", errors="replace") if schema and fmt else ""
    name = schema.name if schema is not None and schema.name else None
    return codec_for(info.channel.message_encoding, name, fmt, text)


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
                else _scanned_channels(until_damage(walk(self._file), self.report))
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
            record = read_record(self._file)
        except DamageError:  # a file cut inside its header: the read says how it is damaged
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
            records = until_damage(walk(self._file), self.report)
            yield from gathered(_messages_of(records, wanted), lambda cid: wanted[cid].info)
            return
        # A handle of its own: the chunks are read in a helper thread (see .ahead).
        with self.path.open("rb") as stream:
            blocks = _indexed_blocks(stream, self._summary, wanted)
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
    chunks = [
        (ordinal, chunk)
        for ordinal, chunk in enumerate(
            sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
        )
        if not chunk.message_index_offsets
        or not wanted.keys().isdisjoint(chunk.message_index_offsets)
    ]
    jobs = (partial(_read_chunk, stream, chunk) for _, chunk in chunks)
    for (ordinal, chunk), (indexes, offset, data, complete) in zip(
        chunks, read_ahead(jobs), strict=True
    ):
        offsets = chunk.message_index_offsets
        channels = [cid for cid in wanted if cid in indexes]
        located = _locate(data, channels, [indexes[cid] for cid in channels]) if complete else None
        if not offsets or located is None:
            raw = _messages_of(inner_records(data), wanted)
            yield from gathered(raw, lambda cid: wanted[cid].info, first=ordinal << 32)
            if not complete:
                msg = f"the file ends in the middle of a chunk at byte {offset}"
                raise DamageError(msg)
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


def _read_chunk(stream: BinaryIO, chunk: Any) -> tuple[dict[int, np.ndarray], int, bytes, bool]:
    """A chunk's message indexes, where it lies, its records inflated and whether it is whole."""
    indexes = _message_indexes(stream, chunk)
    stream.seek(chunk.chunk_start_offset)
    record = read_record(stream)
    if record is None or record[1] != Opcode.CHUNK:
        msg = f"the index points to byte {chunk.chunk_start_offset}, where there is no chunk"
        raise DamageError(msg)
    offset, _, body, complete = record
    return indexes, offset, chunk_data(offset, body, complete), complete


def _locate(
    data: bytes, channels: list[int], entries: list[np.ndarray]
) -> list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] | None:
    """Where the payloads of each channel's messages lie in a chunk, None if the index is off.

    A message record is its opcode, its length (8 bytes), the channel id (2),
    the sequence (4), the log and publish times (8 each) and the payload. All
    channels are located at once.
    """
    buffer = np.frombuffer(data, dtype=np.uint8)
    counts = [len(e) for e in entries]
    if not sum(counts):
        empty = np.zeros(0, dtype=np.int64)
        return [(empty, empty, empty, empty) for _ in channels]
    offsets = np.concatenate([e[:, 1] for e in entries]).astype(np.int64)
    if offsets.min() < 0 or offsets.max() + 31 > len(buffer):
        return None
    lengths = gather(buffer, offsets + 1, "<u8").astype(np.int64)
    found = gather(buffer, offsets + 9, "<u2")
    if (
        (buffer[offsets] != Opcode.MESSAGE).any()
        or (found != np.repeat(np.array(channels, dtype=np.int64), counts)).any()
        or (lengths < 22).any()
        or (offsets + 9 + lengths).max() > len(buffer)
    ):
        return None
    times = gather(buffer, offsets + 15, "<u8").astype(np.int64)
    starts, sizes = offsets + 31, lengths - 22
    ends = np.cumsum(counts).tolist()
    return [
        (starts[a:b], sizes[a:b], times[a:b], offsets[a:b])
        for a, b in zip([0, *ends[:-1]], ends, strict=True)
    ]
