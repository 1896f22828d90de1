"""Time-stamped samples of poses and gripper states, and their alignment in time.

Times are float64 seconds since the Unix epoch (sub-microsecond resolution
for recordings of this century, plenty for 1 kHz robot state).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .transforms import FloatArray, slerp, transforms_from_pq


@dataclass(frozen=True)
class Gap:
    """Where interpolation would have to bridge more than the tolerance."""

    time: float
    before: float | None
    after: float | None

    def describe(self, origin: float) -> str:
        """Say where the gap is, in seconds from ``origin``."""
        if self.before is None and self.after is not None:
            return f"no sample before {self.after - origin:.3f} s"
        if self.after is None and self.before is not None:
            return f"no sample after {self.before - origin:.3f} s"
        assert self.before is not None
        assert self.after is not None
        return (
            f"no sample between {self.before - origin:.3f} s and {self.after - origin:.3f} s "
            f"({self.after - self.before:.3f} s)"
        )


@dataclass(frozen=True)
class PoseTrack:
    """Poses of one frame over time, in one parent frame.

    Attributes:
        times: ``(n,)`` sorted sample times; a static track has one sample
            that holds at every time.
        positions: ``(n, 3)`` metres.
        quaternions: ``(n, 4)`` unit, x y z w.
        static: True when the pose is the same at all times (``/tf_static``).
    """

    times: FloatArray
    positions: FloatArray
    quaternions: FloatArray
    static: bool = False

    def __post_init__(self) -> None:
        if not (len(self.times) == len(self.positions) == len(self.quaternions)):
            msg = "times, positions and quaternions must have the same length"
            raise ValueError(msg)

    @classmethod
    def constant(cls, position: FloatArray, quaternion: FloatArray) -> PoseTrack:
        """A static track holding one pose at every time."""
        return cls(
            np.zeros(1),
            np.asarray(position, dtype=np.float64).reshape(1, 3),
            np.asarray(quaternion, dtype=np.float64).reshape(1, 4),
            static=True,
        )

    @property
    def span(self) -> tuple[float, float]:
        """First and last sample time."""
        return float(self.times[0]), float(self.times[-1])

    def find_gap(self, query: FloatArray, max_gap: float) -> Gap | None:
        """Return the first place where ``query`` times need more than ``max_gap`` of bridging."""
        if self.static or len(query) == 0:
            return None
        times = self.times
        after = np.searchsorted(times, query, side="left")
        # Exact hits need no bridging.
        exact = (after < len(times)) & (times[after.clip(max=len(times) - 1)] == query)
        before_time = np.where(after > 0, times[(after - 1).clip(min=0)], -np.inf)
        after_time = np.where(after < len(times), times[after.clip(max=len(times) - 1)], np.inf)
        # Outside the samples the nearest one is held (not extrapolated) within max_gap.
        head = after == 0
        tail = after == len(times)
        too_far = np.where(
            head,
            after_time - query > max_gap,
            np.where(tail, query - before_time > max_gap, after_time - before_time > max_gap),
        )
        too_far &= ~exact
        if not too_far.any():
            return None
        i = int(np.argmax(too_far))
        return Gap(
            float(query[i]),
            None if head[i] else float(before_time[i]),
            None if tail[i] else float(after_time[i]),
        )

    def at(self, query: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Interpolate at ``(m,)`` times: positions linearly, orientations by slerp.

        Outside the sampled span the nearest sample is held. Check gaps with
        :meth:`find_gap` first.

        Returns:
            ``(m, 3)`` positions and ``(m, 4)`` quaternions.
        """
        query = np.asarray(query, dtype=np.float64)
        if self.static or len(self.times) == 1:
            m = len(query)
            return np.repeat(self.positions[:1], m, axis=0), np.repeat(
                self.quaternions[:1], m, axis=0
            )
        times = self.times
        hi = np.searchsorted(times, query, side="right").clip(1, len(times) - 1)
        lo = hi - 1
        dt = times[hi] - times[lo]
        u = np.where(dt > 0, (query - times[lo]) / np.where(dt > 0, dt, 1.0), 0.0).clip(0.0, 1.0)
        positions = self.positions[lo] + u[:, np.newaxis] * (
            self.positions[hi] - self.positions[lo]
        )
        quats = slerp(self.quaternions[lo], self.quaternions[hi], u)
        return positions, quats

    def transforms_at(self, query: FloatArray) -> FloatArray:
        """``(m, 4, 4)`` transforms interpolated at ``query`` times."""
        positions, quats = self.at(query)
        return transforms_from_pq(positions, quats)


@dataclass(frozen=True)
class GripperTrack:
    """Gripper samples: either widths in metres or closed flags.

    Attributes:
        times: ``(n,)`` sorted sample times.
        values: ``(n,)`` widths (m), or 1.0 closed / 0.0 open when ``binary``.
        binary: True for std_msgs/Bool sources (true = closed).
    """

    times: FloatArray
    values: FloatArray
    binary: bool = False
