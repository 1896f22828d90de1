"""What every recording adapter gives the rest of lira.

An adapter opens one container format (MCAP, ROS1 bag, rosbag2) with its
third-party library and yields :class:`Message` objects: the topic, the time
and the decoded message. Nothing outside ``lira_cli.recording`` imports the
recording libraries.
"""

from __future__ import annotations

from collections.abc import Collection, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol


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
    """

    topic: str
    msgtypes: list[str]
    count: int | None
    first: float | None = None
    last: float | None = None
    connections: int = 1
    problem: str | None = None

    @property
    def rate(self) -> float | None:
        """Mean message rate in Hz, None when fewer than two messages or times unknown."""
        if self.count is None or self.count < 2 or self.first is None or self.last is None:
            return None
        span = self.last - self.first
        return (self.count - 1) / span if span > 0 else None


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
    """

    damage: str | None = None
    last_good: float | None = None
    first_good: float | None = None
    undecodable: dict[str, int] = field(default_factory=dict)
    skipped: dict[str, str] = field(default_factory=dict)
    notes: dict[str, str] = field(default_factory=dict)

    def saw(self, time: float) -> None:
        """Record that a message at ``time`` was read intact."""
        if self.first_good is None or time < self.first_good:
            self.first_good = time
        if self.last_good is None or time > self.last_good:
            self.last_good = time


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

    def messages(self, topics: Collection[str]) -> Iterator[Message]:
        """Decode the messages of ``topics`` (in file order, not necessarily time order).

        Damage ends the iteration early and is described in :attr:`report`;
        messages of topics whose definition cannot be used are skipped and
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
