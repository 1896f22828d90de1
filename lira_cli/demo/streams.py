"""One recording read into what a demonstration needs: the roles' poses in the base frame, the gripper."""

from __future__ import annotations

import contextlib
import hashlib
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import DataError, ProgressCallback, RoleError, Warn, plural
from ..extract import is_tf_topic
from ..geometry.tf import TfEdge, TfTree
from ..geometry.tracks import Gap, GripperTrack
from ..geometry.transforms import FloatArray
from ..recording import TopicStats
from ..recording.ahead import in_one_thread as in_one_thread  # noqa: PLC0414 - re-exported for learn.reading
from .inventory import Inventory, PoseSeries, take_inventory
from .roles import Roles, RoleSpec, Source, resolve_roles


class FrameTrack:
    """The pose of a frame (or of the end-effector) in the base frame, evaluated on demand.

    Args:
        what: How to name it in errors (``frame 'box1' (/vrpn/box1/pose)``).
        tree: The recording's TF tree.
        base: The base frame.
        series: Pose samples of a topic, expressed in ``series.frame_id``; or
        tf_frame: A TF frame.
        origin: Time that error messages count seconds from.
    """

    def __init__(
        self,
        what: str,
        tree: TfTree,
        base: str,
        *,
        series: PoseSeries | None = None,
        tf_frame: str | None = None,
        origin: float = 0.0,
    ) -> None:
        self.what = what
        self.tree = tree
        self.base = base
        self.series = series
        self.tf_frame = tf_frame
        self.origin = origin
        if series is not None:
            self.parent = series.frame_id or base
            self.sample_times: FloatArray | None = series.track.times
        else:
            assert tf_frame is not None
            self.parent = tf_frame
            self.sample_times = tree.dynamic_times(tf_frame, base) if tf_frame in tree else None

    @property
    def static(self) -> bool:
        """True when the frame does not move in the base frame (only static TF edges)."""
        return self.sample_times is None

    def _edge_gap(self, edge: TfEdge, gap: Gap) -> str:
        return (
            f"{self.what}: TF edge {edge.parent} -> {edge.child} has {gap.describe(self.origin)}, "
            "more than `max_gap`; record TF without dropouts or raise `max_gap`"
        )

    def transforms(self, times: FloatArray, max_gap: float) -> FloatArray:
        """``(n, 4, 4)`` poses in the base frame at ``times``.

        Raises:
            DataError: A sample gap longer than ``max_gap`` must be bridged, or the
                frame is not connected to the base.
        """
        times = np.asarray(times, dtype=np.float64)
        if self.parent != self.base and not self.tree.connected(self.parent, self.base):
            msg = (
                f"{self.what}: its poses are in {self.parent!r}, which the TF tree does not connect "
                f"to the base frame {self.base!r}; record the transform (e.g. on /tf_static) or "
                "choose `base`"
            )
            raise DataError(msg)
        parent2base = self.tree.transforms(self.parent, self.base, times, max_gap, self._edge_gap)
        if self.series is None:
            return parent2base
        gap = self.series.track.find_gap(times, max_gap)
        if gap is not None:
            msg = (
                f"{self.what}: {gap.describe(self.origin)}, more than the `max_gap` of {max_gap:g} s; "
                "record the frame without dropouts or raise `max_gap`"
            )
            raise DataError(msg)
        return np.asarray(parent2base @ self.series.track.transforms_at(times), dtype=np.float64)


#: End-effector samples whose positions go into :attr:`DemoStreams.recorded`.
FINGERPRINT_SAMPLES = 64


@dataclass
class DemoStreams:
    """Everything of one recording that a demonstration needs, as arrays."""

    path: Path
    format_name: str
    roles: Roles
    ee: FrameTrack
    gripper: GripperTrack
    frames: dict[str, FrameTrack]
    start: float
    end: float
    #: SHA-256 of the recording's files, filled in by whoever hashed them.
    sha256: str = ""

    @property
    def recorded(self) -> str:
        """SHA-256 of what was recorded, whatever the container: the end-effector's and the
        gripper's sample times (to the microsecond), the gripper's values, and the positions
        of the end-effector and of every frame (by name) at :data:`FINGERPRINT_SAMPLES` of the
        end-effector's samples (to the micrometre). A bag and its ``rosbags-convert`` copy
        have the same; the same motion with the objects elsewhere does not."""
        digest = hashlib.sha256()
        ee_times = np.asarray(self.ee.sample_times, dtype=np.float64)
        picked = ee_times[np.linspace(0, len(ee_times) - 1, FINGERPRINT_SAMPLES).astype(np.int64)]
        tracks = [self.ee, *(self.frames[name] for name in sorted(self.frames))]
        positions = []
        for name, track in zip(["", *sorted(self.frames)], tracks, strict=True):
            digest.update(name.encode("utf-8", errors="replace") + b"\0")
            with contextlib.suppress(DataError):  # a frame that cannot be placed there
                positions.append(track.transforms(picked, math.inf)[:, :3, 3])
        for values, scale in (
            (ee_times, 1e6),
            (self.gripper.times, 1e6),
            (self.gripper.values, 1e7),
            *((p, 1e6) for p in positions),
        ):
            digest.update(
                np.round(np.asarray(values, dtype=np.float64) * scale).astype(np.int64).tobytes()
            )
        return digest.hexdigest()


def _selection(spec: RoleSpec) -> Callable[[TopicStats], bool] | None:
    """Only the named topics (and TF) when every role is named by a flag."""
    if not spec.explicit:
        return None
    named = {spec.ee or "", spec.gripper or ""}
    for flag in spec.frames:
        named.add(flag.partition("=")[2] if "=" in flag else flag)
    named = {n.lstrip("/") for n in named if n and not n.startswith("tf:")}

    def select(stats: TopicStats) -> bool:
        return is_tf_topic(stats) or stats.topic.lstrip("/") in named

    return select


def load_streams(
    path: Path,
    spec: RoleSpec,
    max_gap: float,
    progress: ProgressCallback | None = None,
    warn: Warn = lambda _: None,
) -> DemoStreams:
    """Read one recording and resolve its roles into tracks in the base frame.

    Raises:
        UsageError, RecordingError, RoleError, DataError: see the messages.
    """
    select = _selection(spec)
    inventory = (
        take_inventory(path, select, progress)
        if select
        else take_inventory(path, progress=progress)
    )
    # Said as soon as known: when a role is then missing, the warnings often say why.
    for message in inventory.reading_warnings():
        warn(message)
    damage = _damage(inventory)
    try:
        roles = resolve_roles(inventory, spec)
    except RoleError as err:
        if damage is None:
            raise
        msg = f"{err.message} (after the damage: {damage})"
        raise RoleError(msg, err.details) from err
    series = inventory.grippers[roles.gripper]
    gripper = GripperTrack(series.times, series.values, series.binary)
    if len(gripper.times) == 0:
        msg = f"{path}: the gripper topic {roles.gripper} has no usable samples"
        raise DataError(_because(msg, damage))
    ee = frame_track(inventory, roles.base, roles.ee, f"{path}: end-effector ({roles.ee})")
    if ee.static:
        msg = f"{path}: the end-effector ({roles.ee}) never moves relative to {roles.base}"
        raise RoleError(_because(msg, damage, "check `ee` and `base`"))
    assert ee.sample_times is not None
    start = max(float(ee.sample_times[0]), float(gripper.times[0]))
    end = min(float(ee.sample_times[-1]), float(gripper.times[-1]))
    if end <= start:
        msg = (
            f"{path}: the end-effector ({roles.ee}) and the gripper ({roles.gripper}) are never "
            "recorded at the same time"
        )
        raise DataError(msg)
    ee.origin = start
    frames: dict[str, FrameTrack] = {}
    for name, source in roles.frames.items():
        track = frame_track(
            inventory, roles.base, source, f"{path}: frame {name!r} ({source})", start
        )
        problem = _outside(track, start, end, max_gap)
        if problem is None:
            frames[name] = track
        elif spec.frames:
            raise DataError(f"{path}: frame {name!r} ({source}) {problem}")
        else:
            warn(f"{path}: frame {name!r} ({source}) {problem}; it is not a candidate")
    for name, reason in roles.skipped.items():
        warn(f"{path}: frame {name!r} is not a candidate: {reason}")
    return DemoStreams(path, inventory.format_name, roles, ee, gripper, frames, start, end)


def _damage(inventory: Inventory) -> str | None:
    """What of the recording could not be read, in a few words; None when nothing."""
    report = inventory.report
    parts = [report.damage] if report.damage else []
    parts += [
        f"{plural(count, 'message')} of {topic} undecodable"
        for topic, count in report.undecodable.items()
    ]
    return ", ".join(parts) if parts else None


def _because(message: str, damage: str | None, advice: str = "") -> str:
    """A failure said as following from the recording's damage, when it has some (not as a
    flag to change), else with its advice."""
    if damage is not None:
        return f"{message}, following from the damage ({damage}): repair the recording or record it again"
    return f"{message}; {advice}" if advice else message


def frame_track(
    inventory: Inventory, base: str, source: Source, what: str, origin: float = 0.0
) -> FrameTrack:
    """The track of a role's source (a pose topic or a TF frame) in the base frame."""
    if source.kind == "tf":
        return FrameTrack(what, inventory.tf, base, tf_frame=source.name, origin=origin)
    return FrameTrack(what, inventory.tf, base, series=inventory.poses[source.name], origin=origin)


def _outside(track: FrameTrack, start: float, end: float, max_gap: float) -> str | None:
    """Why a frame cannot be used in ``[start, end]``, or None."""
    if track.static:
        return None
    times = track.sample_times
    assert times is not None
    if len(times) == 0:
        return "is never seen"
    if times[-1] < start - max_gap or times[0] > end + max_gap:
        return (
            f"is seen only from {times[0] - start:.2f} s to {times[-1] - start:.2f} s, outside the "
            f"demonstration (0.00 s to {end - start:.2f} s)"
        )
    return None
