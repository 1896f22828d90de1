"""Gripper events: where a demonstration is cut into movement primitives.

Two detectors, both with hysteresis and a minimum dwell (a new state counts
only if it lasts ``min_dwell`` seconds, so a noise spike or a slow, wavering
closing gives one event, not several):

- Absolute (``--closed-below`` / ``--open-above``): closed below one width,
  open above another; the band between them changes nothing.
- Relative (the default): the gripper closes when its width falls
  ``width_change`` below the widest it has been since the last event, and
  opens when it rises ``width_change`` above the narrowest. This finds grasps
  of objects of any size in one task (a cucumber and an apple), which fixed
  width thresholds cannot. ``width_change`` comes from the observed width
  range: 15 % of it, and never less than five times the sensor noise.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt

from ..errors import DataError, UsageError
from ..geometry.tracks import GripperTrack
from ..geometry.transforms import FloatArray
from .settings import CHANGE_FRACTION

#: A width range narrower than this has no events to find (m).
MIN_WIDTH_RANGE = 0.002
#: The width change is at least this many times the sensor noise.
NOISE_FACTOR = 5.0

EventKind = Literal["grasp", "release"]
BoolArray = npt.NDArray[np.bool_]


@dataclass(frozen=True)
class Thresholds:
    """How gripper states are told apart.

    Either absolute widths (``closed_below``, ``open_above``) or a relative
    ``width_change``; all None for Bool grippers.
    """

    closed_below: float | None = None
    open_above: float | None = None
    width_change: float | None = None


def _noise(values: FloatArray) -> float:
    """Robust standard deviation of sample-to-sample changes (MAD of differences)."""
    if len(values) < 3:
        return 0.0
    diffs = np.diff(values)
    return float(1.4826 * np.median(np.abs(diffs - np.median(diffs))) / np.sqrt(2.0))


def auto_thresholds(
    tracks: Sequence[tuple[str, GripperTrack]],
    closed_below: float | None = None,
    open_above: float | None = None,
) -> Thresholds:
    """Thresholds from the widths pooled over demonstrations, unless given.

    Args:
        tracks: ``(recording, track)`` pairs.
        closed_below: Absolute threshold, or None.
        open_above: Absolute threshold, or None.

    Raises:
        UsageError: Only one absolute threshold, or open below closed.
        DataError: The widths never change enough to hold an event.
    """
    if (closed_below is None) != (open_above is None):
        msg = "`closed_below` and `open_above` go together: give both, or neither for automatic detection"
        raise UsageError(msg)
    if closed_below is not None and open_above is not None:
        if open_above < closed_below:
            msg = f"`open_above` ({open_above:g} m) must not be below `closed_below` ({closed_below:g} m)"
            raise UsageError(msg)
        return Thresholds(closed_below=closed_below, open_above=open_above)
    widths = [t.values for _, t in tracks if not t.binary and len(t.values)]
    if not widths:
        return Thresholds()
    pooled = np.concatenate(widths)
    low, high = float(pooled.min()), float(pooled.max())
    if high - low < MIN_WIDTH_RANGE:
        names = ", ".join(name for name, t in tracks if not t.binary)
        msg = (
            f"{names}: no gripper events: the gripper width stays between {low:.4f} and "
            f"{high:.4f} m; record the gripper closing and opening, or set `closed_below` and "
            "`open_above`"
        )
        raise DataError(msg)
    noise = max(_noise(w) for w in widths)
    return Thresholds(width_change=max(CHANGE_FRACTION * (high - low), NOISE_FACTOR * noise))


def _runs(mask: BoolArray) -> list[tuple[int, int]]:
    """``[start, stop)`` index ranges where ``mask`` is true."""
    padded = np.concatenate(([False], mask.astype(bool), [False]))
    edges = np.flatnonzero(padded[1:] != padded[:-1])
    return list(zip(edges[::2].tolist(), edges[1::2].tolist(), strict=True))


def _zone_events(
    times: FloatArray, closed_zone: BoolArray, open_zone: BoolArray, min_dwell: float
) -> tuple[bool, list[tuple[float, EventKind]]]:
    candidates: list[tuple[int, bool]] = []
    for zone, closing in ((closed_zone, True), (open_zone, False)):
        for start, stop in _runs(zone):
            if times[stop - 1] - times[start] >= min_dwell:
                candidates.append((start, closing))
    candidates.sort()
    closed = bool(closed_zone[0])
    state = closed
    events: list[tuple[float, EventKind]] = []
    for start, closing in candidates:
        if closing != state:
            state = closing
            events.append((float(times[start]), "grasp" if closing else "release"))
    return closed, events


def _relative_events(
    times: FloatArray, widths: FloatArray, change: float, min_dwell: float
) -> tuple[bool, list[tuple[float, EventKind]]]:
    events: list[tuple[float, EventKind]] = []
    # A demonstration normally starts open; one that starts nearer its narrowest is holding something.
    closed = at_start = bool(widths[0] < 0.5 * (widths.min() + widths.max()))
    extreme = float(widths[0])
    n = len(widths)
    # First sample at least min_dwell after each sample (n when the recording ends first).
    dwell_end = np.searchsorted(times, times + min_dwell, side="left")
    for i in range(1, n):
        w = float(widths[i])
        level = extreme + change if closed else extreme - change
        beyond = (w > level) if closed else (w < level)
        if not beyond:
            extreme = min(extreme, w) if closed else max(extreme, w)
            continue
        stop = int(dwell_end[i])
        window = widths[i : stop + 1]
        held = stop < n and bool((window > level).all() if closed else (window < level).all())
        if held:
            closed = not closed
            events.append((float(times[i]), "grasp" if closed else "release"))
            extreme = w
    return at_start, events


def detect_events(
    track: GripperTrack, thresholds: Thresholds, min_dwell: float
) -> tuple[bool, list[tuple[float, EventKind]]]:
    """Gripper events of one track.

    Returns:
        ``(closed_at_start, events)``: the initial state and ``(time, kind)``
        pairs in time order, the time being where the new state began.
    """
    times, values = track.times, track.values
    if len(times) == 0:
        return False, []
    if track.binary:
        closed_zone = values > 0.5
        return _zone_events(times, closed_zone, ~closed_zone, min_dwell)
    if thresholds.width_change is not None:
        return _relative_events(times, values, thresholds.width_change, min_dwell)
    assert thresholds.closed_below is not None
    assert thresholds.open_above is not None
    return _zone_events(
        times, values < thresholds.closed_below, values > thresholds.open_above, min_dwell
    )
