"""rosbag2 recordings: bag directories and bare ``.db3`` files.

The only reader module that imports ``rosbags.rosbag2``. sqlite3 storage is read
with rosbags' reader (which also undoes per-message zstd compression); mcap
storage files are plain ROS2 MCAP files and go through
:mod:`.mcap`, which reads damaged ones up to the damage. A directory
without ``metadata.yaml`` (the recorder was killed before writing it) is read
from the storage files it holds.
"""

from __future__ import annotations

import re
import sqlite3
from collections.abc import Collection, Iterable, Iterator
from dataclasses import replace
from functools import partial
from pathlib import Path
from typing import Any

from ..errors import RecordingError
from .base import (
    Block,
    Codec,
    ConnectionStats,
    Message,
    ReadReport,
    Recording,
    TopicStats,
    decoded_messages,
    definition_problem,
    format_problem,
    gathered,
    ros_type_name,
    topics_from_connections,
    until_damage,
)
from .codecs import decompress
from .mcap import McapRecording
from .typesys import DefinitionFormat, codec_for

ZSTD_MAGIC = b"\x28\xb5\x2f\xfd"


def storage_files(directory: Path) -> list[Path]:
    """The storage files (``.db3``, ``.mcap``) of a bag directory, in name order."""
    return sorted(p for p in directory.iterdir() if p.suffix in (".db3", ".mcap") and p.is_file())


class RosbagsRecording:
    """A rosbag2 bag read with rosbags' reader: a directory with ``metadata.yaml`` or one ``.db3``.

    Raises:
        RecordingError: The bag cannot be opened.
    """

    def __init__(self, path: Path) -> None:
        self.path = path
        self.report = ReadReport()
        # Imported here: a bag read from its storage files alone never needs it (50 ms).
        from rosbags.rosbag2 import Reader  # noqa: PLC0415

        try:
            self._reader: Any = Reader(path)
            self._reader.open()
        except Exception as err:  # rosbags, apsw and yaml raise their own types
            msg = f"{path}: cannot open the rosbag2 bag: {format_problem(err)}"
            raise RecordingError(msg) from err
        files = [path] if path.is_file() else storage_files(path)
        self._dbs = [p for p in files if p.suffix == ".db3"]
        names = [path.name] if path.is_file() else [p.name for p in path.iterdir()]
        self.format_name = f"rosbag2 ({'sqlite3' if any('.db3' in n for n in names) else 'mcap'})"
        #: Per-message or per-file zstd compression, which only the directory reader undoes.
        self.compressed = bool(self._reader.compression_mode)

    def close(self) -> None:
        """Close the bag."""
        self._reader.close()

    def container(self) -> dict[str, str]:
        """Storage id, compression mode and format, as metadata.yaml records them."""
        facts = {"storage": "sqlite3" if self._dbs else "mcap"}
        mode = self._reader.compression_mode
        if mode:
            facts["compression"] = f"{self._reader.compression_format or '?'} per {mode}"
        else:
            facts["compression"] = "none"
        return facts

    def _spans(self) -> dict[str, tuple[int, int, int]]:
        """Count, first and last timestamp (ns) per topic, straight from the sqlite index."""
        spans: dict[str, list[int]] = {}
        for db in self._dbs:
            try:
                with sqlite3.connect(f"file:{db}?immutable=1", uri=True) as conn:
                    rows = conn.execute(
                        "SELECT t.name, count(*), min(m.timestamp), max(m.timestamp) "
                        "FROM messages m JOIN topics t ON m.topic_id = t.id GROUP BY t.name"
                    ).fetchall()
            except sqlite3.Error:
                continue
            for name, count, first, last in rows:
                span = spans.setdefault(name, [0, first, last])
                span[0] += count
                span[1], span[2] = min(span[1], first), max(span[2], last)
        return {name: (c, f, last) for name, (c, f, last) in spans.items()}

    def topics(self) -> list[TopicStats]:
        """Every topic with its types, counts and time span."""
        spans = self._spans()
        topics = topics_from_connections(
            ConnectionStats(
                c.topic,
                ros_type_name(c.msgtype),
                max(c.msgcount, 0),
                problem=definition_problem(partial(_codec, c)),
                encoding=getattr(c.ext, "serialization_format", "cdr"),
            )
            for c in self._reader.connections
        )
        for stats in topics:
            if stats.topic in spans:
                stats.count, first, last = spans[stats.topic]
                stats.first, stats.last = first / 1e9, last / 1e9
        return topics

    def messages(self, topics: Collection[str]) -> Iterator[Message]:
        """Decode the messages of ``topics`` one by one; damage ends the iteration early."""
        return decoded_messages(self.blocks(topics), self.report)

    def blocks(self, topics: Collection[str]) -> Iterator[Block]:
        """The raw messages of ``topics``, joined into blocks per connection."""
        wanted = {c.id: c for c in self._reader.connections if c.topic in topics}
        if not wanted:
            return
        if self._reader.compression_mode == "message" and self._dbs:
            # Each message is compressed on its own: one that does not inflate is skipped and
            # counted, not the end of the reading (rosbags' reader stops at the first).
            by_topic = {c.topic: c.id for c in reversed(list(wanted.values()))}
            stored_rows = until_damage(self._sqlite_rows(list(by_topic)), self.report)
            raw = self._inflated(stored_rows, by_topic)
        else:
            messages = self._reader.messages(connections=list(wanted.values()))
            rows = until_damage(messages, self.report)
            raw = ((conn.id, timestamp, self._payload(stored)) for conn, timestamp, stored in rows)
        yield from gathered(raw, lambda cid: _info(wanted[cid]))

    def _sqlite_rows(self, topics: list[str]) -> Iterator[tuple[str, int, bytes]]:
        """``(topic, timestamp, stored bytes)`` of the topics' messages, file by file, in time order."""
        marks = ", ".join("?" for _ in topics)
        for db in self._dbs:
            with sqlite3.connect(f"file:{db}?immutable=1", uri=True) as conn:
                yield from conn.execute(
                    "SELECT t.name, m.timestamp, m.data FROM messages m JOIN topics t "
                    f"ON m.topic_id = t.id WHERE t.name IN ({marks}) ORDER BY m.timestamp",
                    topics,
                )

    def _inflated(
        self, rows: Iterable[tuple[str, int, bytes]], by_topic: dict[str, int]
    ) -> Iterator[tuple[int, int, bytes]]:
        for topic, timestamp, stored in rows:
            try:
                data = decompress(stored, "zstd")
            except Exception:  # noqa: BLE001 - zstandard raises its own error on a bad blob
                self.report.undecodable[topic] = self.report.undecodable.get(topic, 0) + 1
                continue
            yield by_topic[topic], timestamp, data

    def _payload(self, stored: bytes) -> bytes:
        if not self.compressed and stored[:4] == ZSTD_MAGIC:
            # Messages compressed per message, in a .db3 read without its metadata.yaml.
            return decompress(stored, "zstd")
        return stored


def _info(conn: Any) -> tuple[str, str, Any]:
    return conn.topic, ros_type_name(conn.msgtype), partial(_codec, conn)


def _codec(conn: Any) -> tuple[Codec, str | None]:
    name = conn.msgdef.format.name
    fmt: DefinitionFormat = "msg" if name == "MSG" else "idl" if name == "IDL" else ""
    encoding = getattr(conn.ext, "serialization_format", "") or "cdr"
    return codec_for(encoding, conn.msgtype, fmt, conn.msgdef.data)


class SplitRecording:
    """Several storage files of one bag read as one recording."""

    def __init__(self, path: Path, parts: list[Recording], format_name: str) -> None:
        self.path = path
        self.format_name = format_name
        self._parts = parts
        self.report = ReadReport()

    def close(self) -> None:
        """Close every part."""
        for part in self._parts:
            part.close()

    def container(self) -> dict[str, str]:
        """The facts of every storage file, and how many there are."""
        facts = {"storage files": str(len(self._parts))}
        for part in self._parts:
            for key, value in part.container().items():
                if key in facts and value not in facts[key].split(", "):
                    facts[key] += f", {value}"
                else:
                    facts.setdefault(key, value)
        return facts

    def topics(self) -> list[TopicStats]:
        """Topics of all parts, merged by name."""
        merged: dict[str, TopicStats] = {}
        for part in self._parts:
            for stats in part.topics():
                have = merged.get(stats.topic)
                if have is None:
                    merged[stats.topic] = stats
                    continue
                have.msgtypes = sorted(set(have.msgtypes) | set(stats.msgtypes))
                have.count = (
                    None
                    if None in (have.count, stats.count)
                    else (have.count or 0) + (stats.count or 0)
                )
                have.encodings = sorted(set(have.encodings) | set(stats.encodings))
                have.first = _min(have.first, stats.first)
                have.last = _max(have.last, stats.last)
                have.problem = have.problem and stats.problem
        return sorted(merged.values(), key=lambda s: s.topic)

    def messages(self, topics: Collection[str]) -> Iterator[Message]:
        """Decode the messages of every part in turn, one by one."""
        return decoded_messages(self.blocks(topics), self.report)

    def blocks(self, topics: Collection[str]) -> Iterator[Block]:
        """Blocks of every part in turn, ordered after the parts before; damage in one part ends the reading."""
        for index, part in enumerate(self._parts):
            for block in part.blocks(topics):
                yield replace(block, order=block.order + (index << _PART_SHIFT))
            self.report.remarks.extend(part.report.remarks)
            if part.report.damage:
                self.report.damage = f"{part.path.name}: {part.report.damage}"
                return


#: Orders of a part's blocks stay below this power of two (chunk number << 32 plus an offset).
_PART_SHIFT = 54


def _min(a: float | None, b: float | None) -> float | None:
    return b if a is None else a if b is None else min(a, b)


def _max(a: float | None, b: float | None) -> float | None:
    return b if a is None else a if b is None else max(a, b)


#: ``compression_mode`` as rosbag2 and rosbags write it for a bag compressed neither per
#: file nor per message.
_UNCOMPRESSED = re.compile(r"^  compression_mode: *(?:''|\"\")? *$", re.MULTILINE)


def says_uncompressed(metadata: Path) -> bool:
    """``metadata.yaml`` says, in the form rosbag2 writes it, that the bag is not compressed:
    then its storage files are read on their own and nothing else in it is needed (rosbags'
    YAML reader would cost a tenth of a second). Anything else goes through rosbags."""
    try:
        text = metadata.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError):
        return False
    first = text.split("\n", 1)[0].rstrip()
    return first == "rosbag2_bagfile_information:" and len(_UNCOMPRESSED.findall(text)) == 1


def open_bag_directory(path: Path) -> Recording:
    """Open a rosbag2 directory (with or without ``metadata.yaml``).

    Raises:
        RecordingError: The directory holds no storage file lira can read.
    """
    problem = None
    metadata = path / "metadata.yaml"
    if metadata.is_file() and not says_uncompressed(metadata):
        try:
            whole = RosbagsRecording(path)
        except RecordingError as err:
            # A killed recorder leaves storage that rosbags refuses; read the files themselves.
            problem = err
        else:
            if whole.compressed:
                # Per-message or per-file zstd: only rosbags' directory reader undoes it.
                return whole
            # Otherwise the storage files are read on their own: rosbags' directory
            # reader drops every message of a topic whose QoS in metadata.yaml
            # differs from the one in the database, and MCAP files are read up to
            # any damage by the MCAP adapter.
            whole.close()
    files = storage_files(path)
    if not files:
        if problem is not None:
            raise problem
        msg = (
            f"{path}: a directory without .db3 or .mcap storage files is not a recording; "
            "pass a rosbag2 bag directory, an .mcap, a .db3 or a ROS1 .bag"
        )
        raise RecordingError(msg)
    parts: list[Recording] = [
        McapRecording(f) if f.suffix == ".mcap" else RosbagsRecording(f) for f in files
    ]
    kinds = sorted({"sqlite3" if f.suffix == ".db3" else "mcap" for f in files})
    if len(parts) == 1 and isinstance(parts[0], McapRecording):
        parts[0].format_name = "rosbag2 (mcap)"  # a bag, whose storage happens to be MCAP
    recording = (
        parts[0]
        if len(parts) == 1
        else SplitRecording(path, parts, f"rosbag2 ({', '.join(kinds)})")
    )
    if problem is not None:
        recording.report.remarks.append(
            f"metadata.yaml could not be used ({problem.message.split(': ', 1)[-1]}); read the storage files themselves"
        )
    return recording


def open_db3(path: Path) -> Recording:
    """A bare ``.db3`` storage file of a rosbag2 bag.

    Raises:
        RecordingError: The file does not end in ``.db3`` (rosbags needs the suffix).
    """
    if path.suffix != ".db3":
        msg = f"{path}: an SQLite file must end in .db3 to be read as rosbag2 storage; rename it"
        raise RecordingError(msg)
    return RosbagsRecording(path)
