"""TF messages (``/tf``, ``/tf_static``): every edge's samples, from ROS and Foxglove types."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..geometry.transforms import FloatArray
from .fields import get, header, stamp_seconds, xyz, xyzw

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


@dataclass
class TfEdgeSamples:
    """Samples of one TF edge: the pose of ``child`` in ``parent``."""

    parent: str
    child: str
    static: bool
    times: list[float] = field(default_factory=list)
    values: list[tuple[float, ...]] = field(default_factory=list)

    def arrays(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(times (n,), positions (n, 3), quaternions (n, 4))``, unsorted."""
        values = np.asarray(self.values, dtype=np.float64).reshape(-1, 7)
        return np.asarray(self.times, dtype=np.float64), values[:, :3], values[:, 3:]


@dataclass
class TfAccumulator:
    """Collects every edge of ``/tf`` and ``/tf_static`` messages."""

    edges: dict[tuple[str, str], TfEdgeSamples] = field(default_factory=dict)

    def add(self, msgtype: str, msg: Any, log_time: float, static: bool) -> None:
        """Take one TF message (several transforms)."""
        for stamp, parent, child, value in TF_READERS[msgtype](msg):
            key = (parent, child)
            edge = self.edges.get(key)
            if edge is None:
                edge = self.edges[key] = TfEdgeSamples(parent, child, static)
            edge.static = edge.static and static
            edge.times.append(stamp if stamp > 0 else log_time)
            edge.values.append(value)
