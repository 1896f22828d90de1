"""Fields of many messages at once, read straight from their raw bytes with numpy.

A :class:`Layout` is compiled from a connection's own message definition
(rosbags' type system parses it): the fields in wire order, nested messages
inlined. :func:`read_columns` walks a whole block of payloads with one array of
positions, one field at a time. A field after a string or a sequence sits at a
different offset in every message, so string lengths and sequence counts are
read as arrays too; a sequence whose count differs between messages splits the
block into parts of equal counts. ROS1 (little endian, packed) and CDR (an
encapsulation header, either byte order, each value aligned to its size from
the end of that header) are both handled.

Only the fields asked for are gathered. The checks are those of rosbags'
deserialisers (string lengths, terminators and UTF-8, sequence counts against
the bytes left, the message size), so a message is valid here exactly when
rosbags decodes it; the others are returned in ``invalid`` for the caller to
decode one by one and count as rosbags does.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from rosbags.typesys.base import normalize_fieldname

from ..arrays import distinct

Encoding = Literal["cdr", "ros1"]
IntArray = np.ndarray[Any, np.dtype[np.int64]]

_SIZES = {
    "bool": 1, "byte": 1, "char": 1, "int8": 1, "uint8": 1,
    "int16": 2, "uint16": 2, "int32": 4, "uint32": 4, "float32": 4,
    "int64": 8, "uint64": 8, "float64": 8,
}  # fmt: skip
_CODES = {"bool": "u1", "byte": "u1", "char": "u1", "float32": "f4", "float64": "f8"}


class LayoutError(Exception):
    """A field the columnar reader does not handle, or a path the layout lacks."""


@dataclass(frozen=True)
class _Value:
    """A primitive, or a fixed-length array of ``count`` of them, at ``path``."""

    path: str
    base: str
    count: int = 1


@dataclass(frozen=True)
class _String:
    path: str


@dataclass(frozen=True)
class _Sequence:
    """A count, then that many elements: one primitive block, or ``element`` repeated."""

    path: str
    element: tuple[Op, ...]
    base: str | None
    minimum: int


Op = _Value | _String | _Sequence


@dataclass(frozen=True)
class Layout:
    """The fields of one message type in wire order, for one encoding.

    Attributes:
        paths: Every readable path (``header.frame_id``, ``O_T_EE``,
            ``transforms[].child_frame_id``) and its numpy dtype (``object``
            for strings).
    """

    encoding: Encoding
    ops: tuple[Op, ...]
    paths: dict[str, np.dtype[Any]] = field(default_factory=dict)


def gather(data: np.ndarray, positions: np.ndarray, dtype: str) -> np.ndarray:
    """The value of ``dtype`` (``"<u4"``, ...) at each byte position of ``data`` (checked in bounds)."""
    width = np.dtype(dtype).itemsize
    raw = np.ascontiguousarray(data[positions[:, None] + np.arange(width)])
    return raw.view(dtype)[:, 0]


def message_fields(store: Any, typename: str) -> list[tuple[str, Any]]:
    """``(name, description)`` of each field of ``typename`` in rosbags' typestore, the names
    as rosbags' messages spell them, without generating its (de)serialisers.

    Raises:
        KeyError: ``typename`` is not in the store.
    """
    return [(normalize_fieldname(name), desc) for name, desc in store.fielddefs[typename][1]]


def compile_layout(store: Any, typename: str, encoding: Encoding) -> Layout:
    """The layout of ``typename`` in rosbags' typestore ``store``.

    Raises:
        LayoutError: A field type the reader does not handle (float128).
    """
    paths: dict[str, np.dtype[Any]] = {}
    return Layout(encoding, _struct(store, typename, "", encoding, paths), paths)


def _struct(
    store: Any, typename: str, prefix: str, encoding: Encoding, paths: dict[str, np.dtype[Any]]
) -> tuple[Op, ...]:
    ops: list[Op] = []
    for name, desc in message_fields(store, typename):
        if name == "structure_needs_at_least_one_member" and encoding == "ros1":
            continue  # rosbags writes no byte for it in ROS1
        ops.extend(_field(store, desc, prefix + name, encoding, paths))
    return tuple(ops)


def _field(
    store: Any, desc: Any, path: str, encoding: Encoding, paths: dict[str, np.dtype[Any]]
) -> list[Op]:
    node = desc[0].name
    if node == "NAME":
        return list(_struct(store, desc[1], path + ".", encoding, paths))
    if node == "BASE":
        return [_primitive(desc[1][0], path, 1, paths)]
    sub, length = desc[1]
    primitive = sub[0].name == "BASE" and sub[1][0] != "string"
    if node == "ARRAY":
        if primitive:
            return [_primitive(sub[1][0], path, length, paths)]
        return [
            op for i in range(length) for op in _field(store, sub, f"{path}[{i}]", encoding, paths)
        ]
    cdr = encoding == "cdr"
    if primitive:
        _primitive(sub[1][0], path + "[]", 1, paths)
        return [_Sequence(path + "[]", (), sub[1][0], _SIZES[sub[1][0]])]
    element = tuple(_field(store, sub, path + "[]", encoding, paths))
    string = sub[0].name == "BASE"
    return [_Sequence(path + "[]", element, None, (5 if cdr else 4) if string else int(cdr))]


def _primitive(base: str, path: str, count: int, paths: dict[str, np.dtype[Any]]) -> Op:
    if base == "string":
        paths[path] = np.dtype(object)
        return _String(path)
    if base not in _SIZES:
        msg = f"field {path} of type {base} is not read as a column"
        raise LayoutError(msg)
    paths[path] = np.dtype(_code(base))
    return _Value(path, base, count)


def _code(base: str) -> str:
    return _CODES.get(base, base[0] + str(_SIZES[base]))


@dataclass
class Part:
    """Messages of a block whose sequences hold equal counts, and their columns.

    Attributes:
        rows: Indices of the messages in the block, ascending.
        columns: Per path asked for, a ``(m, k)`` array: k = 1 for a value
            or string, the length of a fixed array, or the count of a sequence
            (strings as an object array of ``str``, bool as ``uint8``).
    """

    rows: IntArray
    columns: dict[str, np.ndarray]


@dataclass
class Columns:
    """What :func:`read_columns` found: the parts, and the messages that did not check out."""

    parts: list[Part]
    invalid: IntArray


def read_columns(
    layout: Layout,
    buffer: bytes | bytearray | memoryview,
    starts: IntArray,
    lengths: IntArray,
    wanted: frozenset[str],
) -> Columns:
    """Read the ``wanted`` paths of the messages ``buffer[starts[i]:starts[i] + lengths[i]]``.

    Raises:
        LayoutError: A wanted path is not a field of the layout.
    """
    missing = sorted(wanted - layout.paths.keys())
    if missing:
        msg = f"the message has no field {missing[0]}"
        raise LayoutError(msg)
    data = np.frombuffer(buffer, dtype=np.uint8)
    if not len(data):
        data = np.zeros(1, dtype=np.uint8)  # every message is empty; gathers stay in bounds
    starts = np.asarray(starts, dtype=np.int64)
    ends = starts + np.asarray(lengths, dtype=np.int64)
    rows = np.arange(len(starts), dtype=np.int64)
    walk = _Walk(data, layout, wanted)
    sane = (starts >= 0) & (ends >= starts) & (ends <= len(buffer))
    if layout.encoding == "ros1":
        walk.invalid.append(rows[~sane])
        if sane.any():
            walk.start(rows[sane], starts[sane], starts[sane], ends[sane], little=True)
    else:
        sane &= ends - starts >= 4
        head = np.where(sane, starts, 0)
        first = data[head] if len(data) else np.zeros(len(head), np.uint8)
        second = data[np.minimum(head + 1, len(data) - 1)] if len(data) else first
        sane &= (first == 0) & (second <= 1)
        walk.invalid.append(rows[~sane])
        for little in (True, False):
            chosen = sane & ((second == 1) == little)
            if chosen.any():
                origin = starts[chosen] + 4
                walk.start(rows[chosen], origin, origin, ends[chosen], little=little)
    parts = sorted(walk.parts, key=lambda p: int(p.rows[0]))
    invalid = np.sort(np.concatenate([*walk.invalid, np.zeros(0, dtype=np.int64)]))
    return Columns(parts, invalid)


#: The most steps a sequence of structures is unrolled into (30 TF transforms take 600).
_MOST_OPS = 100_000


@dataclass
class _State:
    """The messages walked together: their rows, positions, bounds and columns so far."""

    rows: IntArray
    pos: IntArray
    origin: IntArray
    end: IntArray
    ok: np.ndarray
    out: dict[str, list[np.ndarray]]

    def subset(self, chosen: np.ndarray) -> _State:
        return _State(
            self.rows[chosen],
            self.pos[chosen],
            self.origin[chosen],
            self.end[chosen],
            self.ok[chosen],
            {path: [a[chosen] for a in arrays] for path, arrays in self.out.items()},
        )


class _Walk:
    def __init__(self, data: np.ndarray, layout: Layout, wanted: frozenset[str]) -> None:
        self.data = data
        self.layout = layout
        self.cdr = layout.encoding == "cdr"
        self.wanted = wanted
        self.parts: list[Part] = []
        self.invalid: list[IntArray] = []
        self.order = "<"

    def start(
        self, rows: IntArray, pos: IntArray, origin: IntArray, end: IntArray, *, little: bool
    ) -> None:
        self.order = "<" if little else ">"
        state = _State(rows, pos, origin, end, np.ones(len(rows), dtype=bool), {})
        self._walk(list(self.layout.ops), 0, state)

    def _walk(self, todo: list[Op], index: int, state: _State) -> None:
        while index < len(todo):
            op = todo[index]
            if isinstance(op, _Value):
                self._value(op, state)
            elif isinstance(op, _String):
                self._string(op, state)
            else:
                counts = self._count(op, state)
                counts_seen = distinct(counts)
                if len(counts_seen) > 1:
                    for count in counts_seen:
                        # Re-read the same count in each part; there it is one value.
                        sub = state.subset(counts == count)
                        sub.pos = sub.pos - 4
                        self._walk(list(todo), index, sub)
                    return
                count = int(counts_seen[0]) if len(counts_seen) else 0
                if op.base is None and count * len(op.element) > _MOST_OPS:
                    # A damaged count (or an absurd message): decoded one by one instead,
                    # rather than unrolled into millions of steps.
                    state.ok[:] = False
                    count = 0
                if op.base is not None:
                    self._value(_Value(op.path, op.base, count), state, empty=count == 0)
                else:
                    todo[index + 1 : index + 1] = [e for _ in range(count) for e in op.element]
            index += 1
        self._finish(state)

    def _align(self, state: _State, size: int) -> None:
        if self.cdr and size > 1:
            state.pos = state.origin + ((state.pos - state.origin + size - 1) & -size)

    def _value(self, op: _Value, state: _State, *, empty: bool = False) -> None:
        size = _SIZES[op.base]
        if not empty:
            self._align(state, min(size, 8))
        width = size * op.count
        state.ok &= state.pos + width <= state.end
        if op.path in self.wanted:
            state.out.setdefault(op.path, []).append(self._gather(state, op.base, op.count))
        state.pos = state.pos + width

    def _gather(self, state: _State, base: str, count: int) -> np.ndarray:
        size = _SIZES[base]
        dtype = np.dtype(self.order + _code(base))
        if count == 0 or not len(state.pos):
            return np.zeros((len(state.pos), count), dtype=dtype.newbyteorder("="))
        index = np.where(state.ok, state.pos, 0)[:, None] + np.arange(size * count)
        np.clip(index, 0, len(self.data) - 1, out=index)
        raw = np.ascontiguousarray(self.data[index])
        return raw.view(dtype).reshape(len(state.pos), count).astype(dtype.newbyteorder("="))

    def _count(self, op: _Sequence, state: _State) -> IntArray:
        self._align(state, 4)
        state.ok &= state.pos + 4 <= state.end
        counts = self._gather(state, "uint32", 1)[:, 0].astype(np.int64)
        state.pos = state.pos + 4
        state.ok &= state.pos + counts * op.minimum <= state.end
        counts[~state.ok] = 0
        return counts

    def _string(self, op: _String, state: _State) -> None:
        self._align(state, 4)
        state.ok &= state.pos + 4 <= state.end
        length = self._gather(state, "uint32", 1)[:, 0].astype(np.int64)
        body = state.pos + 4
        state.ok &= body + length <= state.end
        if self.cdr:
            state.ok &= length >= 1
        length[~state.ok] = int(self.cdr)
        if self.cdr:
            state.ok &= self.data[np.clip(body + length - 1, 0, len(self.data) - 1)] == 0
        texts = self._texts(body, length - int(self.cdr), state)
        if op.path in self.wanted:
            state.out.setdefault(op.path, []).append(texts[:, None])
        state.pos = body + length

    def _texts(self, body: IntArray, size: IntArray, state: _State) -> np.ndarray:
        """The strings as ``str``; a message whose string is not UTF-8 is marked invalid."""
        texts = np.full(len(body), "", dtype=object)
        for n in distinct(size[state.ok]):
            if n == 0:
                continue
            chosen = np.flatnonzero(state.ok & (size == n))
            raw = np.ascontiguousarray(self.data[body[chosen, None] + np.arange(n)])
            unique, inverse = np.unique(raw.view(f"V{n}").ravel(), return_inverse=True)
            decoded = np.empty(len(unique), dtype=object)
            for i, value in enumerate(unique):
                try:
                    decoded[i] = bytes(value).decode()
                except UnicodeDecodeError:
                    decoded[i] = None
            texts[chosen] = decoded[inverse]
            bad = chosen[texts[chosen] == None]  # noqa: E711 - elementwise on an object array
            state.ok[bad] = False
            texts[bad] = ""
        return texts

    def _finish(self, state: _State) -> None:
        if self.cdr:
            state.ok &= (state.pos <= state.end) & (state.end - state.pos <= 3)
        else:
            state.ok &= state.pos == state.end
        self.invalid.append(state.rows[~state.ok])
        if not state.ok.any():
            return
        columns = {}
        for path in self.wanted:
            arrays = [a[state.ok] for a in state.out.get(path, [])]
            dtype = self.layout.paths[path]
            columns[path] = (
                np.concatenate(arrays, axis=1)
                if arrays
                else np.zeros((int(state.ok.sum()), 0), dtype=dtype)
            )
        self.parts.append(Part(state.rows[state.ok], columns))
