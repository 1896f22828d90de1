"""Decoded messages, or whole blocks read as columns, into numpy arrays per topic."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, TypeVar

from ..recording import Block, Codec, Decoding, Message, Recording
from ..recording.base import compacted, concatenated
from ..recording.columns import LayoutError, read_columns
from .gripper import JOINT_STATE_PATHS, SCALAR_PATHS, JointStateAccumulator, ScalarAccumulator
from .kinds import FINGER_JOINT, JOINT_STATE_TYPES, Kind
from .poses import POSE_READERS, PoseAccumulator
from .tf import TF_COLUMNS, TfAccumulator


@dataclass
class Collector:
    """Per topic, the accumulator its kind needs; the TF topics share one.

    Blocks are read as columns (:mod:`lira_cli.recording.columns`) where the
    message type has a columnar reader and the connection a layout; the rest,
    and any message whose bytes do not check out, is decoded one by one.

    Args:
        kinds: The kind of every topic to collect.
        columnar: Read blocks as columns where possible (False: decode every
            message one by one, the reference the columns are tested against).
    """

    kinds: dict[str, Kind]
    columnar: bool = True
    tf: TfAccumulator = field(default_factory=TfAccumulator)
    poses: dict[str, PoseAccumulator] = field(default_factory=dict)
    joints: dict[str, JointStateAccumulator] = field(default_factory=dict)
    scalars: dict[str, ScalarAccumulator] = field(default_factory=dict)
    #: Messages read as columns (the others were decoded one by one).
    read_as_columns: int = 0

    def _accumulator(self, topic: str, msgtype: str) -> Any:
        kind = self.kinds[topic]
        if kind == "tf":
            return self.tf
        if kind == "pose":
            if topic not in self.poses:
                self.poses[topic] = PoseAccumulator(msgtype)
            return self.poses[topic]
        if kind == "joints":
            if topic not in self.joints:
                self.joints[topic] = JointStateAccumulator(FINGER_JOINT)
            return self.joints[topic]
        if topic not in self.scalars:
            self.scalars[topic] = ScalarAccumulator(binary=kind == "bool")
        return self.scalars[topic]

    def add(self, message: Message, order: int) -> None:
        """Take one decoded message of a collected topic, at position ``order`` in the file."""
        accumulator = self._accumulator(message.topic, message.msgtype)
        if accumulator is self.tf:
            static = message.topic.lstrip("/") == "tf_static"
            self.tf.add(message.msgtype, message.data, message.time, static, order)
        else:
            accumulator.add(message.data, message.time, order)

    def _paths(self, topic: str, msgtype: str) -> frozenset[str] | None:
        kind = self.kinds[topic]
        if kind == "tf":
            return TF_COLUMNS[msgtype].paths if msgtype in TF_COLUMNS else None
        if kind == "pose":
            spec = POSE_READERS[msgtype].columns if msgtype in POSE_READERS else None
            return spec.paths if spec else None
        if kind == "joints":
            return JOINT_STATE_PATHS if msgtype in JOINT_STATE_TYPES else None
        return SCALAR_PATHS

    def add_block(self, block: Block, codec: Codec, decoding: Decoding) -> None:
        """Take a block of a collected topic: as columns where possible, else one by one."""
        paths = self._paths(block.topic, block.msgtype) if self.columnar else None
        layout = codec.layout() if paths else None
        columns = None
        if layout is not None and paths is not None:
            try:
                columns = read_columns(layout, block.buffer, block.starts, block.lengths, paths)
            except LayoutError:
                columns = None
        if columns is None:
            for row, message in decoding.decode_rows(block, codec, range(len(block))):
                self.add(message, int(block.order[row]))
            return
        accumulator = self._accumulator(block.topic, block.msgtype)
        for part in columns.parts:
            self.read_as_columns += len(part.rows)
            times = block.times[part.rows]
            decoding.report.saw(int(times.min()) / 1e9)
            decoding.report.saw(int(times.max()) / 1e9)
            log_times, order = times / 1e9, block.order[part.rows]
            if accumulator is self.tf:
                static = block.topic.lstrip("/") == "tf_static"
                self.tf.add_columns(part.columns, log_times, order, static)
            else:
                accumulator.add_columns(part.columns, log_times, order)
        for row, message in decoding.decode_rows(block, codec, columns.invalid):
            self.add(message, int(block.order[row]))

    def finish(self) -> None:
        """Put the topics in the order of their first message in the file."""
        self.poses = _by_first(self.poses)
        self.joints = _by_first(self.joints)
        self.scalars = _by_first(self.scalars)


A = TypeVar("A", PoseAccumulator, JointStateAccumulator, ScalarAccumulator)


def _by_first(table: dict[str, A]) -> dict[str, A]:
    return dict(sorted(table.items(), key=lambda item: item[1].rows.first or (0, 0)))


def collect(
    recording: Recording,
    kinds: dict[str, Kind],
    progress: Callable[[int], None] | None = None,
    *,
    columnar: bool = True,
) -> Collector:
    """Read the topics of ``kinds`` from ``recording`` into arrays.

    ``progress`` is told the number of messages read so far after every block.
    """
    collected = Collector(kinds, columnar)
    decoding = Decoding(recording.report)
    held = _Held()
    done = 0
    for block in recording.blocks(list(kinds)):
        codec = decoding.block_codec(block)
        if codec is not None:
            if columnar and len(block) < HOLD_BELOW:
                # A chunk holds few messages of a connection next to camera images:
                # join their payloads so each walk over the fields covers many.
                if (joined := held.add(block, BATCH)) is not None:
                    collected.add_block(joined, codec, decoding)
            else:
                collected.add_block(block, codec, decoding)
        done += len(block)
        if progress is not None:
            progress(done)
    for joined in held.rest():
        codec = decoding.block_codec(joined)
        assert codec is not None
        collected.add_block(joined, codec, decoding)
    collected.finish()
    return collected


#: Messages of one connection read as columns in one go.
BATCH = 4096
#: Blocks with fewer messages are held and joined into batches; larger ones are read as
#: they come (a walk over a thousand messages costs little more per message than over
#: four thousand).
HOLD_BELOW = 1024


@dataclass
class _Held:
    """Payloads of small blocks per connection, copied out of their chunks until a batch is full."""

    _blocks: dict[Any, list[Block]] = field(default_factory=dict)
    _counts: dict[Any, int] = field(default_factory=dict)

    def add(self, block: Block, batch: int) -> Block | None:
        """Hold ``block``; the batch of its connection once ``batch`` messages are held."""
        # Copied now, so the chunk's buffer (with its images) is released.
        self._blocks.setdefault(block.key, []).append(compacted(block))
        self._counts[block.key] = self._counts.get(block.key, 0) + len(block)
        if self._counts[block.key] < batch:
            return None
        return self._take(block.key)

    def _take(self, key: Any) -> Block:
        del self._counts[key]
        return concatenated(self._blocks.pop(key))

    def rest(self) -> list[Block]:
        """Every batch still held."""
        return [self._take(key) for key in list(self._blocks)]
