"""What lira understands of ROS (and Foxglove JSON) messages, turned into arrays.

The only place that knows message types and their fields. Every type lira
uses is registered here with the kind of data it gives:

- ``tf``: ``/tf`` and ``/tf_static`` (:data:`~.tf.TF_READERS`);
- ``pose``: one pose per message (:data:`~.poses.POSE_READERS`), some of
  them a robot's end-effector state;
- ``joints``: sensor_msgs/JointState, whose finger joints add up to a width;
- ``width`` and ``bool``: std_msgs scalars, a width or a closed flag.

:class:`Collector` takes decoded messages one at a time and hands back
numpy arrays per topic; no message object leaves this package.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any, Literal, TypeVar

import numpy as np

from ..recording import Block, Codec, Decoding, Message, Recording, TopicStats
from ..recording.columns import LayoutError, read_columns
from .gripper import JOINT_STATE_PATHS, SCALAR_PATHS, JointStateAccumulator, ScalarAccumulator
from .poses import POSE_READERS, PoseAccumulator, PoseReader
from .tf import TF_COLUMNS, TF_READERS, TfAccumulator, TfEdgeSamples

Kind = Literal["tf", "pose", "joints", "width", "bool"]

JOINT_STATE_TYPES = frozenset({"sensor_msgs/JointState"})
WIDTH_TYPES = frozenset({"std_msgs/Float32", "std_msgs/Float64"})
BOOL_TYPES = frozenset({"std_msgs/Bool"})
#: How the gripper types read in messages to the user.
GRIPPER_TYPES_TEXT = "sensor_msgs/JointState, std_msgs Float32/Float64 or Bool"

#: Joints whose positions add up to the gripper width.
FINGER_JOINT = re.compile(r"finger", re.IGNORECASE)


def is_tf_topic(stats: TopicStats) -> bool:
    """``/tf`` or ``/tf_static`` (any spelling of the slash) of a TF type."""
    return stats.topic.lstrip("/") in ("tf", "tf_static") and any(
        t in TF_READERS for t in stats.msgtypes
    )


def kind_of(stats: TopicStats) -> Kind | None:
    """The kind of data a topic gives, None when lira does not use its type."""
    types = set(stats.msgtypes)
    if is_tf_topic(stats):
        return "tf"
    if types & POSE_READERS.keys():
        return "pose"
    if types & JOINT_STATE_TYPES:
        return "joints"
    if types & WIDTH_TYPES:
        return "width"
    if types & BOOL_TYPES:
        return "bool"
    return None


def is_robot_state(msgtype: str) -> bool:
    """A robot state message: an end-effector pose in the arm's base frame."""
    reader = POSE_READERS.get(msgtype)
    return reader is not None and reader.robot_state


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
            if columnar and len(block) < BATCH:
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


@dataclass
class _Held:
    """Payloads of small blocks per connection, copied out of their chunks until a batch is full."""

    _blocks: dict[Any, list[Block]] = field(default_factory=dict)
    _counts: dict[Any, int] = field(default_factory=dict)

    def add(self, block: Block, batch: int) -> Block | None:
        """Hold ``block``; the batch of its connection once ``batch`` messages are held."""
        # Copied now, so the chunk's buffer (with its images) is released.
        view = memoryview(block.buffer)
        ends = (block.starts + block.lengths).tolist()
        payloads = b"".join([view[a:b] for a, b in zip(block.starts.tolist(), ends, strict=True)])
        blocks = self._blocks.setdefault(block.key, [])
        blocks.append(replace(block, buffer=payloads))
        self._counts[block.key] = self._counts.get(block.key, 0) + len(block)
        if self._counts[block.key] < batch:
            return None
        return self._take(block.key)

    def _take(self, key: Any) -> Block:
        blocks = self._blocks.pop(key)
        del self._counts[key]
        lengths = np.concatenate([b.lengths for b in blocks])
        starts = np.zeros(len(lengths), dtype=np.int64)
        np.cumsum(lengths[:-1], out=starts[1:])
        return replace(
            blocks[0],
            buffer=b"".join(b.buffer for b in blocks),
            starts=starts,
            lengths=lengths,
            times=np.concatenate([b.times for b in blocks]),
            order=np.concatenate([b.order for b in blocks]),
        )

    def rest(self) -> list[Block]:
        """Every batch still held."""
        return [self._take(key) for key in list(self._blocks)]


__all__ = [
    "BOOL_TYPES",
    "FINGER_JOINT",
    "GRIPPER_TYPES_TEXT",
    "JOINT_STATE_TYPES",
    "POSE_READERS",
    "TF_READERS",
    "WIDTH_TYPES",
    "Collector",
    "JointStateAccumulator",
    "Kind",
    "PoseAccumulator",
    "PoseReader",
    "ScalarAccumulator",
    "TfAccumulator",
    "TfEdgeSamples",
    "collect",
    "is_robot_state",
    "is_tf_topic",
    "kind_of",
]
