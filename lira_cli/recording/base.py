"""What every recording adapter gives the rest of lira.

An adapter opens one container format (MCAP, ROS1 bag, rosbag2) with its
third-party library and hands out :class:`Block` objects: the raw payloads of
one connection lying in one buffer, with their times and their order in the
file, and the codec that decodes them (see :mod:`.typesys`). Nothing outside
``lira_cli.recording`` imports the recording libraries.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Iterable, Iterator, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, BinaryIO, Protocol, TypeVar

import numpy as np

if TYPE_CHECKING:
    from .columns import IntArray, Layout

T = TypeVar("T")


@dataclass
class TopicStats:
    """One topic of a recording, as far as its index tells without decoding.

    Attributes:
        topic: Topic name as recorded (with or without a leading slash).
        msgtypes: Message types on this topic in ROS notation (``pkg/Name``),
            one per distinct type among its connections.
        count: Number of messages, None when the index does not say.
        first: Time of the first message (s since epoch), None if unknown.
        last: Time of the last message, None if unknown.
        connections: Number of connections (publishers) on the topic.
        problem: Why its messages cannot be decoded, None when they can.
        encodings: How its messages are serialised (``cdr``, ``ros1``, ``json``).
    """

    topic: str
    msgtypes: list[str]
    count: int | None
    first: float | None = None
    last: float | None = None
    connections: int = 1
    problem: str | None = None
    encodings: list[str] = field(default_factory=list)

    @property
    def rate(self) -> float | None:
        """Mean message rate in Hz; None where a rate would mean nothing: times unknown, fewer
        than :data:`RATE_MESSAGES` messages, or a span shorter than :data:`RATE_SPAN`."""
        if self.count is None or self.count < RATE_MESSAGES or self.first is None:
            return None
        span = (self.last or self.first) - self.first
        return (self.count - 1) / span if span >= RATE_SPAN else None


#: A rate is given from this many messages over at least this many seconds (7 messages
#: in 10 ms are a burst, not 600 Hz).
RATE_MESSAGES = 3
RATE_SPAN = 0.5


@dataclass(frozen=True)
class ConnectionStats:
    """What an index says of one connection (one publisher of one type on a topic)."""

    topic: str
    msgtype: str
    count: int | None
    first: float | None = None
    last: float | None = None
    problem: str | None = None
    encoding: str = ""


def topics_from_connections(connections: Iterable[ConnectionStats]) -> list[TopicStats]:
    """Connections merged per topic, sorted by topic name.

    A topic's problem is reported only when none of its connections can be decoded.
    """
    by_topic: dict[str, list[ConnectionStats]] = {}
    for conn in connections:
        by_topic.setdefault(conn.topic, []).append(conn)
    stats = []
    for topic, conns in by_topic.items():
        counts = [c.count for c in conns]
        firsts = [c.first for c in conns if c.first is not None]
        lasts = [c.last for c in conns if c.last is not None]
        problems = [c.problem for c in conns if c.problem]
        stats.append(
            TopicStats(
                topic=topic,
                msgtypes=sorted({c.msgtype for c in conns}),
                count=None if None in counts else sum(c or 0 for c in counts),
                first=min(firsts) if firsts else None,
                last=max(lasts) if lasts else None,
                connections=len(conns),
                problem=problems[0] if len(problems) == len(conns) else None,
                encodings=sorted({c.encoding for c in conns if c.encoding}),
            )
        )
    return sorted(stats, key=lambda s: s.topic)


@dataclass(frozen=True)
class Message:
    """A decoded message.

    Attributes:
        topic: Topic name.
        time: Log (receive) time in seconds since the epoch.
        msgtype: ``pkg/Name`` type of the message.
        data: The decoded message: an object with the ROS field names as
            attributes, or a dict for JSON channels.
    """

    topic: str
    time: float
    msgtype: str
    data: Any


@dataclass
class ReadReport:
    """What went wrong while reading, for the caller to warn about.

    Attributes:
        damage: Description of the damage that ended reading early, or None.
        last_good: Time of the last message read before the damage.
        first_good: Time of the first message read.
        undecodable: Per topic, the number of messages that failed to decode.
        skipped: Per topic, why it was skipped (definition missing or unparseable).
        notes: Per topic, a remark on how it was decoded (standard definition used).
        remarks: About the recording as a whole (a metadata file that could not be used).
    """

    damage: str | None = None
    last_good: float | None = None
    first_good: float | None = None
    undecodable: dict[str, int] = field(default_factory=dict)
    skipped: dict[str, str] = field(default_factory=dict)
    notes: dict[str, str] = field(default_factory=dict)
    remarks: list[str] = field(default_factory=list)

    def saw(self, time: float) -> None:
        """Record that a message at ``time`` was read intact."""
        if self.first_good is None or time < self.first_good:
            self.first_good = time
        if self.last_good is None or time > self.last_good:
            self.last_good = time


Decoder = Callable[[bytes | memoryview], Any]


def _no_layout() -> Layout | None:
    return None


@dataclass(frozen=True)
class Codec:
    """How the messages of one connection are read.

    Attributes:
        decode: Bytes of one message to the decoded message.
        layout: The columnar layout of the type (see :mod:`.columns`), None
            when its messages can only be decoded one by one (JSON).
    """

    decode: Decoder
    layout: Callable[[], Layout | None] = _no_layout


class DefinitionError(Exception):
    """A message definition cannot be used; the message says why."""


def definition_problem(build: Callable[[], object]) -> str | None:
    """Why ``build`` cannot make a decoder, or None when it can."""
    try:
        build()
    except DefinitionError as err:
        return str(err)
    return None


@dataclass(frozen=True)
class Block:
    """Raw messages of one connection, lying in one buffer (a chunk, or payloads joined).

    Attributes:
        key: The connection, as the adapter knows it.
        topic: Topic name.
        msgtype: ``pkg/Name`` type.
        build: Makes the connection's :class:`Codec` (and a note), or raises
            :class:`DefinitionError`.
        buffer: The bytes the messages lie in.
        starts: Offset of each message in ``buffer``.
        lengths: Length of each message.
        times: Log time of each message in ns.
        order: Position of each message in the file, comparable across blocks.
    """

    key: Any
    topic: str
    msgtype: str
    build: Callable[[], tuple[Codec, str | None]]
    buffer: bytes | bytearray | memoryview
    starts: IntArray
    lengths: IntArray
    times: IntArray
    order: IntArray

    def __len__(self) -> int:
        return len(self.starts)

    def payload(self, index: int) -> memoryview:
        """The bytes of message ``index``."""
        start = int(self.starts[index])
        return memoryview(self.buffer)[start : start + int(self.lengths[index])]


ConnectionInfo = tuple[str, str, Callable[[], tuple[Codec, str | None]]]


def _starts(lengths: IntArray) -> IntArray:
    """Offsets of messages of these lengths laid end to end."""
    starts = np.zeros(len(lengths), dtype=np.int64)
    np.cumsum(lengths[:-1], out=starts[1:])
    return starts


def joined_block(
    key: Any,
    info: ConnectionInfo,
    times: Sequence[int] | IntArray,
    payloads: Sequence[bytes | memoryview],
    order: Sequence[int] | IntArray,
) -> Block:
    """A block of messages met one by one: their payloads joined into one buffer."""
    lengths = np.fromiter((len(p) for p in payloads), dtype=np.int64, count=len(payloads))
    topic, msgtype, build = info
    return Block(
        key,
        topic,
        msgtype,
        build,
        b"".join(payloads),
        _starts(lengths),
        lengths,
        np.asarray(times, dtype=np.int64),
        np.asarray(order, dtype=np.int64),
    )


def compacted(block: Block) -> Block:
    """The block with its payloads copied out of its buffer (a chunk, with its images)."""
    view = memoryview(block.buffer)
    ends = (block.starts + block.lengths).tolist()
    payloads = [view[a:b] for a, b in zip(block.starts.tolist(), ends, strict=True)]
    return replace(block, buffer=b"".join(payloads), starts=_starts(block.lengths))


def concatenated(blocks: Sequence[Block]) -> Block:
    """Blocks of one connection as one, in the order given."""
    lengths = np.concatenate([b.lengths for b in blocks])
    return replace(
        blocks[0],
        buffer=b"".join(b.buffer for b in blocks),
        starts=_starts(lengths),
        lengths=lengths,
        times=np.concatenate([b.times for b in blocks]),
        order=np.concatenate([b.order for b in blocks]),
    )


def gathered(
    messages: Iterable[tuple[Any, int, bytes]],
    info: Callable[[Any], ConnectionInfo],
    size: int = 4096,
    first: int = 0,
) -> Iterator[Block]:
    """Messages met one by one ``(key, time_ns, payload)``, as blocks of up to ``size``.

    Their order is their position in ``messages``, counted from ``first``.
    """
    pending: dict[Any, tuple[list[int], list[bytes], list[int]]] = {}
    for seen, (key, time_ns, data) in enumerate(messages, start=first):
        times, payloads, order = pending.setdefault(key, ([], [], []))
        times.append(time_ns)
        payloads.append(data)
        order.append(seen)
        if len(times) >= size:
            del pending[key]
            yield joined_block(key, info(key), times, payloads, order)
    for key, (times, payloads, order) in pending.items():
        yield joined_block(key, info(key), times, payloads, order)


class Decoding:
    """Codecs per connection; what goes wrong is recorded in a :class:`ReadReport`.

    A connection whose definition cannot be used is skipped (``report.skipped``),
    a message that does not decode is counted (``report.undecodable``): neither
    stops the other connections.
    """

    def __init__(self, report: ReadReport) -> None:
        self.report = report
        self._codecs: dict[Any, Codec | None] = {}

    def codec(
        self, key: Any, topic: str, msgtype: str, build: Callable[[], tuple[Codec, str | None]]
    ) -> Codec | None:
        """The codec of connection ``key``, built on first use; None when it cannot be."""
        if key not in self._codecs:
            try:
                codec, note = build()
            except DefinitionError as err:
                self.report.skipped[topic] = f"{msgtype}: {err}"
                self._codecs[key] = None
            else:
                if note:
                    self.report.notes[topic] = f"{msgtype}: {note}"
                self._codecs[key] = codec
        return self._codecs[key]

    def block_codec(self, block: Block) -> Codec | None:
        """The codec of a block's connection."""
        return self.codec(block.key, block.topic, block.msgtype, block.build)

    def decode(
        self, decoder: Decoder, raw: bytes | memoryview, topic: str, msgtype: str, time_ns: int
    ) -> Message | None:
        """One message, or None (counted) when its bytes do not decode."""
        try:
            value = decoder(raw)
        except Exception:  # noqa: BLE001 - one corrupt message must not stop the others
            self.report.undecodable[topic] = self.report.undecodable.get(topic, 0) + 1
            return None
        time = time_ns / 1e9
        self.report.saw(time)
        return Message(topic, time, msgtype, value)

    def decode_rows(
        self, block: Block, codec: Codec, rows: Iterable[int]
    ) -> Iterator[tuple[int, Message]]:
        """Messages ``rows`` of ``block`` decoded one by one, with their row."""
        for row in rows:
            message = self.decode(
                codec.decode, block.payload(row), block.topic, block.msgtype, int(block.times[row])
            )
            if message is not None:
                yield int(row), message


def decoded_messages(blocks: Iterable[Block], report: ReadReport) -> Iterator[Message]:
    """Every message of ``blocks`` decoded one by one (skipping undecodable ones)."""
    decoding = Decoding(report)
    for block in blocks:
        codec = decoding.block_codec(block)
        if codec is not None:
            for _, message in decoding.decode_rows(block, codec, range(len(block))):
                yield message


def bytes_left(stream: BinaryIO) -> int:
    """Bytes from the position to the end of ``stream`` (a damaged length is checked against it)."""
    here = stream.tell()
    end = stream.seek(0, 2)
    stream.seek(here)
    return max(0, end - here)


def until_damage(records: Iterable[T], report: ReadReport) -> Iterator[T]:
    """The items of ``records`` until reading one fails; the failure becomes ``report.damage``."""
    try:
        yield from records
    except Exception as err:  # noqa: BLE001 - decompressors, struct and sqlite each raise their own on damage
        report.damage = format_problem(err)


class Recording(Protocol):
    """An open recording."""

    path: Path
    #: Human name of the container format, e.g. ``"MCAP"``, ``"ROS1 bag"``.
    format_name: str
    #: Filled while :meth:`messages` runs.
    report: ReadReport

    def topics(self) -> list[TopicStats]:
        """Every topic, with what the index says of it."""
        ...

    def container(self) -> dict[str, str]:
        """What the container says of itself: compression, chunk count, storage id."""
        ...

    def blocks(self, topics: Collection[str]) -> Iterator[Block]:
        """The raw messages of ``topics``, a block per connection and chunk.

        Damage ends the iteration early and is described in :attr:`report`.
        """
        ...

    def messages(self, topics: Collection[str]) -> Iterator[Message]:
        """Decode the messages of ``topics`` one by one, block by block.

        Messages of topics whose definition cannot be used are skipped and
        listed in ``report.skipped``.
        """
        ...

    def close(self) -> None:
        """Release the file handles."""
        ...


def ros_type_name(msgtype: str) -> str:
    """Normalise a ROS1 or ROS2 type name to ``pkg/Name`` (``pkg/msg/Name`` loses ``msg``)."""
    parts = msgtype.strip().split("/")
    if len(parts) == 3 and parts[1] == "msg":
        return f"{parts[0]}/{parts[2]}"
    return msgtype.strip()


def format_problem(exc: BaseException) -> str:
    """First line of an exception's message, for reports."""
    lines = [line.strip() for line in str(exc).strip().splitlines() if line.strip()]
    if not lines:
        return type(exc).__name__
    # Parsers put the offending text after a "Could not parse:" line; keep the verdict only.
    return lines[0].rstrip(":")
