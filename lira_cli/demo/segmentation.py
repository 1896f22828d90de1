"""A demonstration cut into segments at its gripper events, with every frame observed at each end."""

from __future__ import annotations

import numpy as np

from ..errors import DataError
from ..geometry.tracks import GripperTrack
from ..geometry.transforms import invert_transforms
from ..model import Demonstration, DemoRoles, DemoSegment, Event, pose_from_transform
from .events import Thresholds, detect_events
from .settings import Settings
from .streams import DemoStreams, FrameTrack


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
            f"or opens during the demonstration; {detail}; check `gripper` or set `closed_below` "
            "and `open_above`"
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
                ee_goal=pose_from_transform(ee2base[k + 1]),
                frame_poses={
                    name: pose_from_transform(poses[k]) for name, poses in frame_poses.items()
                },
                manipulated=carried,
            )
        )
    return Demonstration(
        source=source,
        sha256=streams.sha256,
        recorded=streams.recorded,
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
