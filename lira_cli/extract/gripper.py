"""Gripper messages: finger joints of sensor_msgs/JointState, std_msgs widths and closed flags."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..geometry.transforms import FloatArray
from .fields import choose_times, get, header, stamp_columns
from .rows import Rows

#: The columns of sensor_msgs/JointState read.
JOINT_STATE_PATHS = frozenset({"header.stamp.sec", "header.stamp.nanosec", "name[]", "position[]"})
#: The column of std_msgs Float32, Float64 and Bool.
SCALAR_PATHS = frozenset({"data"})


@dataclass
class JointStateAccumulator:
    """Collects the summed positions of the finger joints of sensor_msgs/JointState.

    Attributes:
        finger: Matches the names of the joints that make up the width.
    """

    finger: re.Pattern[str]
    rows: Rows = field(default_factory=lambda: Rows(("stamp", "log_time", "width")))
    #: Every list of joint names met: where first, and the indices of its finger joints.
    _lists: dict[tuple[str, ...], tuple[tuple[int, int], list[int]]] = field(default_factory=dict)

    def _fingers_of(self, names: tuple[str, ...], order: int) -> list[int]:
        known = self._lists.get(names)
        if known is None:
            index = [i for i, n in enumerate(names) if self.finger.search(n)]
            self._lists[names] = ((order, 0), index)
            return index
        if (order, 0) < known[0]:
            self._lists[names] = ((order, 0), known[1])
        return known[1]

    def _ordered_lists(self) -> list[tuple[tuple[str, ...], list[int]]]:
        return [(names, i) for names, (_, i) in sorted(self._lists.items(), key=lambda x: x[1][0])]

    @property
    def names_seen(self) -> list[str]:
        """Every joint name seen on the topic, in order of appearance."""
        seen: list[str] = []
        for names, _ in self._ordered_lists():
            seen.extend(n for n in names if n not in seen)
        return seen

    @property
    def fingers(self) -> tuple[str, ...]:
        """The finger joints of the first message that has some (empty when none has)."""
        for names, index in self._ordered_lists():
            if index:
                return tuple(names[i] for i in index)
        return ()

    def add(self, msg: Any, log_time: float, order: int) -> None:
        """Take one message; messages without finger joints (arm-only) are skipped."""
        names = tuple(str(n) for n in (get(msg, "name") or ()))
        index = self._fingers_of(names, order)
        if not index:
            return
        positions = get(msg, "position")
        if positions is None or len(positions) < len(names):
            return
        stamp, _ = header(msg)
        self.rows.append(order, 0, stamp, log_time, float(sum(float(positions[i]) for i in index)))

    def add_columns(
        self, columns: dict[str, np.ndarray], log_times: FloatArray, order: np.ndarray
    ) -> None:
        """Take a block of messages read as columns (:data:`JOINT_STATE_PATHS`)."""
        names, positions = columns["name[]"], columns["position[]"].astype(np.float64)
        stamps = stamp_columns(columns, "header.stamp")[:, 0]
        rows = np.arange(len(order))
        if names.shape[1]:
            lists, which = np.unique(names.astype(str), axis=0, return_inverse=True)
        else:
            lists, which = np.zeros((1, 0), dtype=str), np.zeros(len(order), dtype=np.int64)
        which = which.reshape(-1)
        for code, row in enumerate(lists):
            chosen = which == code
            index = self._fingers_of(tuple(str(n) for n in row), int(order[chosen].min()))
            if not index or positions.shape[1] < len(row):
                continue
            width = np.zeros(int(chosen.sum()))
            for i in index:
                width = width + positions[chosen, i]
            self.rows.extend(order[chosen], 0, stamps[rows[chosen]], log_times[chosen], width)

    def arrays(self) -> tuple[FloatArray, FloatArray]:
        """``(times (n,), widths (n,))``, in file order."""
        stamps, log_times, widths = self.rows.arrays()
        return choose_times(stamps, log_times), widths


@dataclass
class ScalarAccumulator:
    """Collects std_msgs Float32/Float64 (a width) or Bool (true = closed)."""

    binary: bool
    rows: Rows = field(default_factory=lambda: Rows(("log_time", "value")))

    def add(self, msg: Any, log_time: float, order: int) -> None:
        """Take one message (std_msgs has no header: the log time is used)."""
        data = get(msg, "data")
        value = (
            (1.0 if data else 0.0) if self.binary else float(data if data is not None else math.nan)
        )
        self.rows.append(order, 0, log_time, value)

    def add_columns(
        self, columns: dict[str, np.ndarray], log_times: FloatArray, order: np.ndarray
    ) -> None:
        """Take a block of messages read as columns (:data:`SCALAR_PATHS`)."""
        data = columns["data"][:, 0]
        values = (data != 0).astype(np.float64) if self.binary else data.astype(np.float64)
        self.rows.extend(order, 0, log_times, values)

    def arrays(self) -> tuple[FloatArray, FloatArray]:
        """``(times (n,), values (n,))``, in file order."""
        log_times, values = self.rows.arrays()
        return log_times, values
