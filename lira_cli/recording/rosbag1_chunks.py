"""Reading the messages of some connections from the indexed chunks of a ROS1 bag.

The index says where every record lies in its chunk, so nothing is parsed
record by record:

- Of uncompressed chunks only the wanted records are read, each from its
  offset up to the next record of any connection, runs of neighbours in one
  ``pread``; several chunks at a time, located with numpy in one go. Camera
  images next to them are never read.
- A compressed chunk is read and inflated whole, in a helper thread ahead of
  the decoding (:mod:`.ahead`), then located the same way.

Where the records disagree with the index, the chunks concerned are read
whole and, if that does not fit either, walked record by record: the result
is then exactly that of a reader that trusts nothing.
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
from .rosbag1_records import BagIndex, ChunkInfo, chunk_data, records

#: Uncompressed chunks are read together until they hold this many wanted messages.
GROUP_MESSAGES = 4096

_Chunk = tuple[int, ChunkInfo, list[int]]
_Located = tuple[np.ndarray, np.ndarray]


def indexed_blocks(fd: int, index: BagIndex, wanted: dict[int, ConnectionInfo]) -> Iterator[Block]:
    """Blocks of the ``wanted`` connections (by id) of the bag open as ``fd``, in file order."""
    groups = _groups(index, wanted)
    jobs = [
        partial(_targeted, fd, group, wanted)
        if group[0][1].compression == "none"
        else partial(_whole, fd, group[0][1])
        for group in groups
    ]
    for group, read in zip(groups, read_ahead(jobs), strict=True):
        if isinstance(read, bytes):
            yield from _chunk_blocks(group[0], read, wanted)
        elif read is not None:
            yield from read
        else:  # the index and the records disagree somewhere in these chunks
            for chunk in group:
                yield from _chunk_blocks(chunk, _whole(fd, chunk[1]), wanted)


def _groups(index: BagIndex, wanted: dict[int, ConnectionInfo]) -> list[list[_Chunk]]:
    """The chunks with a wanted connection: each compressed one alone, uncompressed ones
    together in file order up to :data:`GROUP_MESSAGES` wanted messages."""
    groups: list[list[_Chunk]] = []
    held = 0
    for ordinal, info in enumerate(index.chunks):
        keys = [key for key in wanted if key in info.entries]
        if not keys:
            continue
        count = sum(len(info.entries[key][1]) for key in keys)
        together = groups and groups[-1][0][1].compression == info.compression == "none"
        if together and held + count <= GROUP_MESSAGES:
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


def _targeted(
    fd: int, group: list[_Chunk], wanted: dict[int, ConnectionInfo]
) -> list[Block] | None:
    """The wanted records of uncompressed chunks, read where they lie; None where the index
    does not allow it (an offset outside its chunk, a record longer than its place)."""
    bounds: list[np.ndarray] = []
    for _, info, _ in group:
        every = np.concatenate([offsets for _, offsets in info.entries.values()])
        if every.min() < 0 or every.max() >= info.data_length:
            return None
        bounds.append(every + info.data_pos)
        bounds.append(np.array([info.data_pos + info.data_length]))
    edges = np.unique(np.concatenate(bounds))
    mine = {key: _in_file(group, key) for key in wanted}
    firsts, lasts, buffer = _read_runs(fd, edges, np.concatenate([m[0] for m in mine.values()]))
    if buffer is None:
        return None  # the file is cut: the chunks read whole say how far it goes
    bases = np.concatenate([[0], np.cumsum(lasts - firsts)[:-1]])
    blocks = []
    for key, (where, times, order) in mine.items():
        if not len(where):
            continue
        run = np.searchsorted(firsts, where, side="right") - 1
        moved = bases[run] + where - firsts[run]
        found = _locate(
            buffer, moved, moved + edges[np.searchsorted(edges, where, "right")] - where
        )
        if found is None:
            return None
        blocks.append((order[0], Block(key, *wanted[key], buffer, *found, times, order)))
    # Ordered as a chunk by chunk read meets them: by each block's first message.
    return [block for _, block in sorted(blocks, key=lambda item: item[0])]


def _in_file(group: list[_Chunk], key: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where ``key``'s records of the group lie in the file, their times and their order."""
    parts = [
        (
            info.data_pos + info.entries[key][1],
            info.entries[key][0],
            (ordinal << 32) + info.entries[key][1],
        )
        for ordinal, info, keys in group
        if key in keys
    ]
    if not parts:
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty, empty
    where, times, order = (np.concatenate(column) for column in zip(*parts, strict=True))
    return where, times, order


def _read_runs(
    fd: int, edges: np.ndarray, starts: np.ndarray
) -> tuple[np.ndarray, np.ndarray, bytearray | None]:
    """Each record starting at ``starts`` up to the next edge, neighbours read in one go,
    into one buffer."""
    mine = np.unique(starts)
    ends = edges[np.searchsorted(edges, mine, side="right")]
    breaks = np.flatnonzero(mine[1:] != ends[:-1]) + 1
    firsts = mine[np.concatenate([[0], breaks])]
    lasts = ends[np.concatenate([breaks - 1, [len(mine) - 1]])]
    sizes = lasts - firsts
    buffer = bytearray(int(sizes.sum()))
    view = memoryview(buffer)
    at = 0
    for first, size in zip(firsts.tolist(), sizes.tolist(), strict=True):
        if os.preadv(fd, [view[at : at + size]], first) != size:
            return firsts, lasts, None
        at += size
    return firsts, lasts, buffer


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
