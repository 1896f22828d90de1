"""TF messages (``/tf``, ``/tf_static``): every edge's samples, from ROS and Foxglove types."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..arrays import distinct
from ..geometry.transforms import FloatArray
from .fields import get, header, stamp_columns, stamp_seconds, xyz, xyzw
from .rows import Rows

#: ``(stamp, parent, child, x y z qx qy qz qw)`` of one transform.
Item = tuple[float, str, str, tuple[float, ...]]


def _ros_items(msg: Any) -> Iterator[Item]:
    for item in get(msg, "transforms") or []:
        stamp, parent = header(item)
        child = str(get(item, "child_frame_id") or "")
        transform = get(item, "transform")
        values = (*xyz(get(transform, "translation")), *xyzw(get(transform, "rotation")))
        yield stamp, parent.lstrip("/"), child.lstrip("/"), values


def _foxglove_items(items: Iterable[Any]) -> Iterator[Item]:
    for item in items:
        stamp = stamp_seconds(get(item, "timestamp"))
        parent = str(get(item, "parent_frame_id") or "")
        child = str(get(item, "child_frame_id") or "")
        values = (*xyz(get(item, "translation")), *xyzw(get(item, "rotation")))
        yield stamp, parent.lstrip("/"), child.lstrip("/"), values


#: Message type to the transforms one message holds.
TF_READERS: dict[str, Callable[[Any], Iterator[Item]]] = {
    "tf2_msgs/TFMessage": _ros_items,
    "tf/tfMessage": _ros_items,
    "foxglove.FrameTransform": lambda msg: _foxglove_items([msg]),
    "foxglove.FrameTransforms": lambda msg: _foxglove_items(get(msg, "transforms") or []),
}


@dataclass(frozen=True)
class TfColumns:
    """Where a TF message type keeps its transforms, as columns of the sequence ``transforms[]``."""

    prefix: str = "transforms[]"

    @property
    def paths(self) -> frozenset[str]:
        """Every path read."""
        p = self.prefix
        return frozenset(
            (
                f"{p}.header.stamp.sec",
                f"{p}.header.stamp.nanosec",
                f"{p}.header.frame_id",
                f"{p}.child_frame_id",
                *(f"{p}.transform.translation.{a}" for a in "xyz"),
                *(f"{p}.transform.rotation.{a}" for a in "xyzw"),
            )
        )


#: TF message types whose messages can be read as columns.
TF_COLUMNS: dict[str, TfColumns] = {
    "tf2_msgs/TFMessage": TfColumns(),
    "tf/tfMessage": TfColumns(),
}


@dataclass
class TfEdgeSamples:
    """Samples of one TF edge: the pose of ``child`` in ``parent``."""

    parent: str
    child: str
    static: bool
    rows: Rows = field(default_factory=lambda: Rows(("time", "values")))

    def __len__(self) -> int:
        return len(self.rows)

    def arrays(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(times (n,), positions (n, 3), quaternions (n, 4))``, in file order."""
        times, values = self.rows.arrays()
        values = values.reshape(-1, 7)
        return times, values[:, :3], values[:, 3:]


@dataclass
class TfAccumulator:
    """Collects every edge of ``/tf`` and ``/tf_static`` messages."""

    _edges: dict[tuple[str, str], TfEdgeSamples] = field(default_factory=dict)

    @property
    def edges(self) -> dict[tuple[str, str], TfEdgeSamples]:
        """Every edge, in the order of their first transform in the file."""
        ordered = sorted(self._edges.items(), key=lambda item: item[1].rows.first or (0, 0))
        return dict(ordered)

    def _edge(self, parent: str, child: str, static: bool) -> TfEdgeSamples:
        edge = self._edges.get((parent, child))
        if edge is None:
            edge = self._edges[(parent, child)] = TfEdgeSamples(parent, child, static)
        edge.static = edge.static and static
        return edge

    def add(self, msgtype: str, msg: Any, log_time: float, static: bool, order: int) -> None:
        """Take one decoded TF message (several transforms), at position ``order`` in the file."""
        for sub, (stamp, parent, child, value) in enumerate(TF_READERS[msgtype](msg)):
            edge = self._edge(parent, child, static)
            edge.rows.append(order, sub, stamp if stamp > 0 else log_time, value)

    def add_columns(
        self, columns: dict[str, np.ndarray], log_times: FloatArray, order: np.ndarray, static: bool
    ) -> None:
        """Take a block of TF messages read as columns (:data:`TF_COLUMNS`), k transforms each."""
        p = TfColumns().prefix
        parents = columns[f"{p}.header.frame_id"]
        m, k = parents.shape
        if not k:
            return
        stamps = stamp_columns(columns, f"{p}.header.stamp")
        times = np.where(stamps > 0, stamps, log_times[:, None]).ravel()
        values = np.stack(
            [columns[f"{p}.transform.translation.{a}"] for a in "xyz"]
            + [columns[f"{p}.transform.rotation.{a}"] for a in "xyzw"],
            axis=2,
        ).reshape(m * k, 7)
        orders = np.repeat(order, k)
        subs = np.tile(np.arange(k, dtype=np.int64), m)
        names, codes = np.unique(
            np.concatenate([parents.ravel(), columns[f"{p}.child_frame_id"].ravel()]),
            return_inverse=True,
        )
        stripped = [str(name).lstrip("/") for name in names]
        pairs = codes[: m * k] * len(names) + codes[m * k :]
        for pair in distinct(pairs):
            chosen = pairs == pair
            parent, child = stripped[pair // len(names)], stripped[pair % len(names)]
            edge = self._edge(parent, child, static)
            edge.rows.extend(orders[chosen], subs[chosen], times[chosen], values[chosen])
