"""From a recording to a demonstration: poses in the base frame, gripper events, segments."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import DataError, RoleError
from ..geometry.tf import TfEdge, TfTree
from ..geometry.tracks import Gap, GripperTrack
from ..geometry.transforms import FloatArray, invert_transforms, pq_from_transforms
from ..model.task import Demonstration, DemoRoles, DemoSegment, Event, Pose
from ..recording import TopicStats, fingerprint
from .events import Thresholds, detect_events
from .inventory import Inventory, PoseSeries, ProgressCallback, take_inventory, usable_kind
from .roles import Roles, RoleSpec, Source, resolve_roles

Warn = Callable[[str], None]


@dataclass(frozen=True)
class Settings:
    """Thresholds of learning (the flags of ``lira learn``)."""

    closed_below: float | None = None
    open_above: float | None = None
    min_dwell: float = 0.1
    min_displacement: float = 0.01
    manipulation_distance: float = 0.02
    variance_tolerance: float = 0.001
    max_gap: float = 0.5
    pairs: bool = False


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
            "more than --max-gap; record TF without dropouts or raise --max-gap"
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
                "choose --base"
            )
            raise DataError(msg)
        parent2base = self.tree.transforms(self.parent, self.base, times, max_gap, self._edge_gap)
        if self.series is None:
            return parent2base
        gap = self.series.track.find_gap(times, max_gap)
        if gap is not None:
            msg = (
                f"{self.what}: {gap.describe(self.origin)}, more than the --max-gap of {max_gap:g} s; "
                "record the frame without dropouts or raise --max-gap"
            )
            raise DataError(msg)
        return np.asarray(parent2base @ self.series.track.transforms_at(times), dtype=np.float64)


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


def _selection(spec: RoleSpec) -> Callable[[TopicStats], bool] | None:
    """Only the named topics (and TF) when every role is named by a flag."""
    if not spec.explicit:
        return None
    named = {spec.ee or "", spec.gripper or ""}
    for flag in spec.frames:
        named.add(flag.partition("=")[2] if "=" in flag else flag)
    named = {n.lstrip("/") for n in named if n and not n.startswith("tf:")}

    def select(stats: TopicStats) -> bool:
        return usable_kind(stats) == "tf" or stats.topic.lstrip("/") in named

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
    roles = resolve_roles(inventory, spec)
    series = inventory.grippers[roles.gripper]
    gripper = GripperTrack(series.times, series.values, series.binary)
    if len(gripper.times) == 0:
        msg = f"{path}: the gripper topic {roles.gripper} has no usable samples"
        raise DataError(msg)
    ee = _frame_track(inventory, roles, roles.ee, f"{path}: end-effector ({roles.ee})")
    if ee.static:
        msg = f"{path}: the end-effector ({roles.ee}) never moves relative to {roles.base}; check --ee and --base"
        raise RoleError(msg)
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
        track = _frame_track(inventory, roles, source, f"{path}: frame {name!r} ({source})")
        track.origin = start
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


def _frame_track(inventory: Inventory, roles: Roles, source: Source, what: str) -> FrameTrack:
    if source.kind == "tf":
        return FrameTrack(what, inventory.tf, roles.base, tf_frame=source.name)
    return FrameTrack(what, inventory.tf, roles.base, series=inventory.poses[source.name])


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


def _pose(transform: FloatArray) -> Pose:
    positions, quats = pq_from_transforms(transform[np.newaxis])
    p, q = positions[0], quats[0]
    return Pose(
        position=(float(p[0]), float(p[1]), float(p[2])),
        orientation=(float(q[0]), float(q[1]), float(q[2]), float(q[3])),
    )


def _carried(
    frame: FrameTrack, ee: FrameTrack, start: float, end: float, settings: Settings
) -> bool:
    """The frame stays within the manipulation distance of the EE and moves with it."""
    if frame.static:
        return False
    times = frame.sample_times
    assert times is not None
    times = times[(times >= start) & (times <= end)]
    if len(times) < 2:
        return False
    try:
        frame2base = frame.transforms(times, settings.max_gap)
        ee2base = ee.transforms(times, settings.max_gap)
    except DataError:
        return False
    frame_in_ee = (invert_transforms(ee2base) @ frame2base)[:, :3, 3]
    drift = np.linalg.norm(frame_in_ee - frame_in_ee[0], axis=1).max()
    moved = np.linalg.norm(frame2base[-1, :3, 3] - frame2base[0, :3, 3])
    return bool(drift < settings.manipulation_distance and moved > settings.manipulation_distance)


def segment_demonstration(
    streams: DemoStreams, source: str, thresholds: Thresholds, settings: Settings
) -> Demonstration:
    """Cut a demonstration at its gripper events and observe every frame at each segment end.

    Raises:
        DataError: No gripper events, or a frame or the EE has no pose at a segment end.
    """
    gripper = streams.gripper
    keep = (gripper.times >= streams.start) & (gripper.times <= streams.end)
    track = GripperTrack(gripper.times[keep], gripper.values[keep], gripper.binary)
    closed, found = detect_events(track, thresholds, settings.min_dwell)
    events = [(t, kind) for t, kind in found if streams.start < t < streams.end]
    if not events:
        if track.binary:
            detail = "it reports the same state throughout"
        elif thresholds.width_change is not None:
            detail = (
                f"its width stays between {track.values.min():.4f} and {track.values.max():.4f} m, "
                f"never changing by the {thresholds.width_change:.4f} m an event needs"
            )
        else:
            detail = (
                f"its width stays between {track.values.min():.4f} and {track.values.max():.4f} m "
                f"(closed below {thresholds.closed_below:.4f}, open above {thresholds.open_above:.4f})"
            )
        msg = (
            f"{streams.path}: no gripper events: the gripper ({streams.roles.gripper}) never closes "
            f"or opens during the demonstration; {detail}; check --gripper or set --closed-below "
            "and --open-above"
        )
        raise DataError(msg)
    bounds = np.array([streams.start, *(t for t, _ in events), streams.end])
    ee2base = streams.ee.transforms(bounds, settings.max_gap)
    n_segments = len(bounds) - 1
    if np.linalg.norm(ee2base[-1, :3, 3] - ee2base[-2, :3, 3]) < settings.min_displacement:
        n_segments -= 1  # the trailing segment moves too little to have a goal
    ends = bounds[1 : n_segments + 1]
    frame_poses = {
        name: track.transforms(ends, settings.max_gap) for name, track in streams.frames.items()
    }
    segments = []
    for k in range(n_segments):
        action = events[k][1] if k < len(events) else "none"
        if k > 0:
            closed = events[k - 1][1] == "grasp"
        carried = (
            sorted(
                name
                for name, frame in streams.frames.items()
                if _carried(frame, streams.ee, bounds[k], bounds[k + 1], settings)
            )
            if closed
            else []
        )
        segments.append(
            DemoSegment(
                index=k + 1,
                start=float(bounds[k] - streams.start),
                end=float(bounds[k + 1] - streams.start),
                action_at_end=action,
                gripper_closed=closed,
                ee_goal=_pose(ee2base[k + 1]),
                frame_poses={name: _pose(poses[k]) for name, poses in frame_poses.items()},
                manipulated=carried,
            )
        )
    return Demonstration(
        source=source,
        sha256=fingerprint(streams.path),
        format=streams.format_name,
        start_time=streams.start,
        duration=streams.end - streams.start,
        roles=DemoRoles(
            ee=str(streams.roles.ee),
            gripper=streams.roles.gripper,
            frames={name: str(streams.roles.frames[name]) for name in streams.frames},
        ),
        events=[Event(time=t - streams.start, kind=kind) for t, kind in events],
        segments=segments,
    )
