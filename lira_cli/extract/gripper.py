"""Gripper messages: finger joints of sensor_msgs/JointState, std_msgs widths and closed flags."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..geometry.transforms import FloatArray
from .fields import choose_times, get, header


@dataclass
class JointStateAccumulator:
    """Collects the summed positions of the finger joints of sensor_msgs/JointState.

    Attributes:
        finger: Matches the names of the joints that make up the width.
        fingers: The finger joints found (empty until a message has some).
        names_seen: Every joint name seen on the topic, in order.
    """

    finger: re.Pattern[str]
    fingers: tuple[str, ...] = ()
    names_seen: list[str] = field(default_factory=list)
    stamps: list[float] = field(default_factory=list)
    log_times: list[float] = field(default_factory=list)
    widths: list[float] = field(default_factory=list)
    _index: dict[tuple[str, ...], list[int]] = field(default_factory=dict)

    def add(self, msg: Any, log_time: float) -> None:
        """Take one message; messages without finger joints (arm-only) are skipped."""
        names = tuple(str(n) for n in (get(msg, "name") or ()))
        index = self._index.get(names)
        if index is None:
            index = self._index[names] = [i for i, n in enumerate(names) if self.finger.search(n)]
            self.names_seen.extend(n for n in names if n not in self.names_seen)
            if index and not self.fingers:
                self.fingers = tuple(names[i] for i in index)
        if not index:
            return
        positions = get(msg, "position")
        if positions is None or len(positions) < len(names):
            return
        stamp, _ = header(msg)
        self.stamps.append(stamp)
        self.log_times.append(log_time)
        self.widths.append(float(sum(float(positions[i]) for i in index)))

    def arrays(self) -> tuple[FloatArray, FloatArray]:
        """``(times (n,), widths (n,))``, unsorted."""
        return choose_times(self.stamps, self.log_times), np.asarray(self.widths, dtype=np.float64)


@dataclass
class ScalarAccumulator:
    """Collects std_msgs Float32/Float64 (a width) or Bool (true = closed)."""

    binary: bool
    log_times: list[float] = field(default_factory=list)
    values: list[float] = field(default_factory=list)

    def add(self, msg: Any, log_time: float) -> None:
        """Take one message (std_msgs has no header: the log time is used)."""
        data = get(msg, "data")
        value = (
            (1.0 if data else 0.0) if self.binary else float(data if data is not None else math.nan)
        )
        self.log_times.append(log_time)
        self.values.append(value)

    def arrays(self) -> tuple[FloatArray, FloatArray]:
        """``(times (n,), values (n,))``, unsorted."""
        return np.asarray(self.log_times, dtype=np.float64), np.asarray(
            self.values, dtype=np.float64
        )
