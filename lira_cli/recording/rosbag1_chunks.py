"""Reading the messages of some connections from the indexed chunks of a ROS1 bag.

The index says where every record lies in its chunk, so nothing is parsed
record by record:

- Chunks are taken in groups of about :data:`GROUP_MESSAGES` wanted messages.
  Of each, only the wanted records are kept, each from its offset up to the
  next record of any connection, in one buffer per group: of an uncompressed
  chunk they are read where they lie (runs of neighbours in one ``preadv``,
  camera images next to them never read); a compressed chunk is inflated and
  they are copied out of it. Each group is read in a helper thread ahead of
  the decoding (:mod:`.ahead`), and located with numpy in one go: a block per
  connection and group.
- Where a chunk does not inflate or is cut, the group stops before it, and
  that chunk and the rest are read one by one, as a reader that trusts
  nothing would: whole, located, and walked record by record where the index
  disagrees with the records. Its damage is raised there, after every message
  before it, exactly as when one thread reads chunk after chunk.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from functools import partial
from io import BytesIO
from typing import Any

import numpy as np

from .ahead import read_ahead
from .base import Block, ConnectionInfo, gathered
from .columns import gather
from .rosbag1_records import BagIndex, ChunkInfo, chunk_data, declared_size, records

#: Chunks are read together until they hold this many wanted messages.
GROUP_MESSAGES = 4096

_Chunk = tuple[int, ChunkInfo, list[int]]
_Located = tuple[np.ndarray, np.ndarray]


def indexed_blocks(fd: int, index: BagIndex, wanted: dict[int, ConnectionInfo]) -> Iterator[Block]:
    """Blocks of the ``wanted`` connections (by id) of the bag open as ``fd``, in file order."""
    groups = _groups(index, wanted)
    jobs = [partial(_grouped, fd, group, wanted) for group in groups]
    for group, (blocks, done) in zip(groups, read_ahead(jobs), strict=True):
        yield from blocks
        for chunk in group[done:]:  # one by one, as a reader that trusts nothing
            yield from _chunk_blocks(chunk, _whole(fd, chunk[1]), wanted)


def _groups(index: BagIndex, wanted: dict[int, ConnectionInfo]) -> list[list[_Chunk]]:
    """The chunks with a wanted connection, in file order, in groups of up to
    :data:`GROUP_MESSAGES` wanted messages (a chunk with more is a group of its own)."""
    groups: list[list[_Chunk]] = []
    held = 0
    for ordinal, info in enumerate(index.chunks):
        keys = [key for key in wanted if key in info.entries]
        if not keys:
            continue
        count = sum(len(info.entries[key][1]) for key in keys)
        if groups and held + count <= GROUP_MESSAGES:
            groups[-1].append((ordinal, info, keys))
            held += count
        else:
            groups.append([(ordinal, info, keys)])
            held = count
    return groups


def _whole(fd: int, info: ChunkInfo) -> bytes:
    """A whole chunk's records, decompressed (as far as a cut one allows)."""
    raw = os.pread(fd, info.data_length, info.data_pos)
    return chunk_data(info.header, raw, len(raw) == info.data_length)


def _chunk_blocks(chunk: _Chunk, data: bytes, wanted: dict[int, ConnectionInfo]) -> Iterator[Block]:
    """The blocks of one chunk read whole; walked record by record where the index is off."""
    ordinal, info, keys = chunk
    end = np.full(1, len(data), dtype=np.int64)
    located = [_locate(data, info.entries[key][1], end) for key in keys]
    if any(found is None for found in located):
        inside = records(BytesIO(data))
        raw = (p for kind, p in inside if kind == "msg" and p[0] in keys)
        yield from gathered(raw, wanted.__getitem__, first=ordinal << 32)
        return
    for key, found in zip(keys, located, strict=True):
        if found is not None and len(found[0]):
            times, offsets = info.entries[key]
            yield Block(key, *wanted[key], data, *found, times, (ordinal << 32) + offsets)


class _Runs:
    """The wanted records of a group's chunks, copied into one buffer as they are taken."""

    def __init__(self) -> None:
        self.size = 0
        #: Each run: copied out of an inflated chunk, or ``(file position, length)``.
        self.pieces: list[bytes | tuple[int, int]] = []
        #: Per connection: position in the buffer, end of its place, time, order.
        self.found: dict[int, list[tuple[np.ndarray, ...]]] = {}

    def add(self, chunk: _Chunk, inflated: bytes | None) -> bool:
        """Take the wanted records of one chunk: read where they lie in the file (an
        uncompressed chunk) or copied out of the ``inflated`` chunk. False when its index
        points outside it."""
        ordinal, info, keys = chunk
        length = info.data_length if inflated is None else len(inflated)
        every = np.concatenate([offsets for _, offsets in info.entries.values()])
        offsets = [info.entries[key][1] for key in keys]
        every_key = np.concatenate(offsets)
        mine = np.sort(every_key)
        if not len(mine):
            return True  # an index record of no messages: nothing to take
        if every.min() < 0 or every.max() >= length:
            return False
        edges = np.sort(np.append(every, length))
        ends = edges[np.searchsorted(edges, mine, side="right")]
        breaks = np.flatnonzero(mine[1:] != ends[:-1]) + 1
        firsts = mine[np.concatenate([[0], breaks])]
        sizes = ends[np.concatenate([breaks - 1, [len(mine) - 1]])] - firsts
        bases = self.size + np.concatenate([[0], np.cumsum(sizes)[:-1]])
        self._copy(info.data_pos, inflated, firsts.tolist(), sizes.tolist())
        # Where each wanted record now lies in the buffer, and the end of its place there.
        run = np.searchsorted(firsts, every_key, side="right") - 1
        moved = bases[run] + every_key - firsts[run]
        place = moved + edges[np.searchsorted(edges, every_key, side="right")] - every_key
        at = 0
        for key, mine_of_key in zip(keys, offsets, strict=True):
            part = slice(at, at + len(mine_of_key))
            at += len(mine_of_key)
            times = info.entries[key][0]
            self.found.setdefault(key, []).append(
                (moved[part], place[part], times, (ordinal << 32) + mine_of_key)
            )
        return True

    def _copy(self, pos: int, inflated: bytes | None, firsts: list[int], sizes: list[int]) -> None:
        if inflated is None:  # read into the buffer once its size is known
            self.pieces.extend(zip([pos + f for f in firsts], sizes, strict=True))
        else:  # copied now, so the inflated chunk (with its images) is let go
            with memoryview(inflated) as source:
                self.pieces.extend(
                    bytes(source[f : f + n]) for f, n in zip(firsts, sizes, strict=True)
                )
        self.size += sum(sizes)

    def read(self, fd: int) -> bytearray | None:
        """The buffer of every run taken; None if the file ends before one of them."""
        buffer = bytearray(self.size)
        at = 0
        with memoryview(buffer) as view:
            for piece in self.pieces:
                if isinstance(piece, bytes):
                    view[at : at + len(piece)] = piece
                    at += len(piece)
                    continue
                where, size = piece
                if os.preadv(fd, [view[at : at + size]], where) != size:
                    return None
                at += size
        return buffer


def _grouped(
    fd: int, group: list[_Chunk], wanted: dict[int, ConnectionInfo]
) -> tuple[list[Block], int]:
    """The blocks of the group's chunks up to the first that needs to be read on its own
    (one that does not inflate, is cut, or whose index disagrees), and how many that is.

    Run in the helper thread; a chunk's damage is raised where it is read on its own.
    """
    runs = _Runs()
    done = 0
    for chunk in group:
        info, inflated = chunk[1], None
        if info.compression != "none":
            try:
                inflated = _whole(fd, info)
            except Exception:  # noqa: BLE001 - each codec raises its own; raised again on its own
                break
            if len(inflated) != declared_size(info.header):
                break  # cut short: read on its own, it gives what it holds and says so
        if not runs.add(chunk, inflated):
            break
        done += 1
    if not done:
        return [], 0
    # A chunk that stopped the group added nothing: its records are read on their own.
    buffer = runs.read(fd)
    if buffer is None:
        return [], 0  # the file is cut: chunk by chunk, each says how far it goes
    blocks = []
    for key, parts in runs.found.items():
        moved, ends, times, order = (np.concatenate(column) for column in zip(*parts, strict=True))
        found = _locate(buffer, moved, ends)
        if found is None:
            return [], 0  # the index and the records disagree: chunk by chunk
        if len(moved):
            blocks.append(Block(key, *wanted[key], buffer, *found, times, order))
    # Ordered as a chunk by chunk read meets them: by each block's first message.
    return sorted(blocks, key=lambda block: int(block.order[0])), done


def _locate(data: Any, off: np.ndarray, ends: np.ndarray) -> _Located | None:
    """Where the payloads of records at ``off`` in ``data`` lie, None if a record does not fit
    before its end in ``ends`` (the next record, or the end of the chunk)."""
    buffer = np.frombuffer(data, dtype=np.uint8)
    if not len(off):
        return off, off
    if off.min() < 0 or (off + 4 > ends).any() or off.max() + 4 > len(buffer):
        return None
    header = off + 4 + gather(buffer, off, "<u4").astype(np.int64)
    if (header + 4 > ends).any():
        return None
    lengths = gather(buffer, header, "<u4").astype(np.int64)
    starts = header + 4
    if (starts + lengths > ends).any():
        return None
    return starts, lengths
