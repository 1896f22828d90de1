"""Telling a teacher's hand on the arm from sensor noise: pushes, moves, rest.

Pure functions of sampled arrays (times in seconds, positions in metres,
forces in newtons, all in the base frame), so that the thresholds can be
tested on synthetic noise:

- a *push* is a signal (the end-effector's displacement away from the
  commanded path, or the arm's estimate of the external force) whose size
  stays above a threshold for a minimum time; its direction is the mean of
  the signal over that run;
- the hand has *let go* once the signal's running median (over
  :data:`SMOOTH` seconds, so that sensor noise cannot keep a hand on the arm)
  has stayed below half the push threshold for a quiet time;
- a hand *leans* on an arm holding its goal when the force is such a push
  and the arm has given way, out of the reach tolerance, the way it leans;
- the arm is *at rest* when its positions over a window stay within a small
  radius of their mean and do not drift; a *move* is the arm at rest away
  from the goal.
"""

from __future__ import annotations

import numpy as np

from ..geometry.transforms import FloatArray, path_deviation

#: Seconds of signal whose median is compared when telling that the hand let go.
SMOOTH = 0.1


def find_push(
    times: FloatArray, signal: FloatArray, threshold: float, min_time: float
) -> tuple[float, FloatArray] | None:
    """The first push in a signal: ``(time it is taken, unit direction)``, None when there is none.

    A push is a run of samples whose norm stays above ``threshold`` for at
    least ``min_time``; it is taken at the sample that completes that time.
    """
    n = len(times)
    if n == 0:
        return None
    above = np.linalg.norm(signal, axis=1) > threshold
    # Where the run of samples above the threshold that each sample ends began: one past
    # the last sample at or before it that was not above.
    index = np.arange(n)
    start = np.maximum.accumulate(np.where(above, -1, index)) + 1
    held = above & (times - times[np.minimum(start, n - 1)] >= min_time)
    taken = np.flatnonzero(held)
    if len(taken) == 0:
        return None
    i = int(taken[0])
    mean = signal[start[i] : i + 1].mean(axis=0)
    return float(times[i]), np.asarray(mean / np.linalg.norm(mean), dtype=np.float64)


def leaning(
    times: FloatArray,
    forces: FloatArray,
    offset: FloatArray,
    threshold: float,
    min_time: float,
    tolerance: float,
) -> bool:
    """A hand leaning on an arm that holds its goal: the force (the estimate less its reading
    at rest there, its running median over :data:`SMOOTH`) is a push of ``threshold`` for
    ``min_time`` (:func:`find_push`), and the
    arm now lies more than ``tolerance`` off the goal (``offset``), the way the force leans
    (within 60 degrees). The arm settling on the goal, a box pressed on another and a hand
    letting go of the arm change the force too, but none takes the arm out of tolerance
    the way the force leans: the last brings it back."""
    # On the running median: a lean is near its threshold, which noise would break up.
    push = find_push(times, running_median(times, forces), threshold, min_time)
    if push is None:
        return False
    size = float(np.linalg.norm(offset))
    return size > tolerance and float(offset @ push[1]) > 0.5 * size


def let_go_at(
    times: FloatArray, signal: FloatArray, threshold: float, quiet: float, after: float
) -> float | None:
    """When the hand let go of the arm: the start of the run, after ``after`` and up to the
    last sample, in which the size of the signal's running median (over :data:`SMOOTH`
    seconds, axis by axis) has stayed below ``threshold``, once it has lasted ``quiet`` seconds; None
    while it has not (yet).

    A running median, not every sample: the size of a force estimate with 1 N of noise on
    each axis is 1.6 N on average and above half of a 5 N threshold one sample in twenty,
    which would keep the hand on the arm for ever; the median of 0.1 s is, with the hand
    gone, about half a newton.
    """
    keep = times >= after
    times, values = times[keep], signal[keep]
    if len(times) == 0:
        return None
    smooth = np.linalg.norm(running_median(times, values), axis=1)
    pressed = np.flatnonzero(smooth >= threshold)
    # The quiet run starts after the last sample still pressed (or at the first sample).
    start = int(pressed[-1]) + 1 if len(pressed) else 0
    if start >= len(times) or times[-1] - times[start] < quiet:
        return None
    return float(times[start])


def running_median(times: FloatArray, values: FloatArray) -> FloatArray:
    """Each sample's median over the :data:`SMOOTH` seconds up to it, axis by axis.

    Vectorised: every window as a row of the widest one's length, the samples before its
    start masked out, sorted; in blocks of :data:`_BLOCK` samples, so that memory stays
    bounded (at 1 kHz a window is 100 samples).
    """
    n, width = len(times), values.shape[1]
    if n == 0:
        return np.empty((0, width), dtype=np.float64)
    first = np.searchsorted(times, times - SMOOTH)
    span = int((np.arange(n) - first).max()) + 1
    padded = np.concatenate([np.full((span - 1, width), np.nan), values.astype(np.float64)])
    windows = np.lib.stride_tricks.sliding_window_view(padded, span, axis=0)  # (n, width, span)
    out = np.empty((n, width), dtype=np.float64)
    for a in range(0, n, _BLOCK):
        rows = np.arange(a, min(a + _BLOCK, n))
        # Window i holds samples i - span + 1 .. i; those before first[i] are not in it.
        before = rows[:, np.newaxis] - span + 1 + np.arange(span) < first[rows, np.newaxis]
        # Sorted, the masked-out samples (NaN) last: the median is the middle of the rest.
        block = np.sort(np.where(before[:, np.newaxis, :], np.nan, windows[rows]), axis=2)
        count = rows - first[rows] + 1
        low = np.take_along_axis(block, ((count - 1) // 2)[:, np.newaxis, np.newaxis], axis=2)
        high = np.take_along_axis(block, (count // 2)[:, np.newaxis, np.newaxis], axis=2)
        out[rows] = (low[:, :, 0] + high[:, :, 0]) / 2
    return out


#: Samples whose running medians are taken at once.
_BLOCK = 2048


def resting_at(
    times: FloatArray, positions: FloatArray, window: float, radius: float
) -> FloatArray | None:
    """Where the arm has rested over the last ``window`` seconds (the mean), None if it moved.

    At rest: nine samples in ten lie within ``radius`` of the mean (sensor jitter may throw
    the odd one farther), and the first and last thirds of the window agree within half
    of it (no slow drift).
    """
    if len(times) < 6 or times[-1] - times[0] < window:
        return None
    recent = positions[times >= times[-1] - window]
    mean = recent.mean(axis=0)
    if float(np.quantile(np.linalg.norm(recent - mean, axis=1), 0.9)) > radius:
        return None
    third = max(len(recent) // 3, 1)
    if (
        float(np.linalg.norm(recent[:third].mean(axis=0) - recent[-third:].mean(axis=0)))
        > radius / 2
    ):
        return None
    return np.asarray(mean, dtype=np.float64)


__all__ = [
    "SMOOTH",
    "find_push",
    "leaning",
    "let_go_at",
    "path_deviation",
    "resting_at",
    "running_median",
]
