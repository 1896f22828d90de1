"""The view as Foxglove messages, written to an MCAP file (``lira view``).

Uses the official Foxglove SDK (``pip install "lira-cli[view]"``): its typed
messages carry Foxglove's own schemas (``foxglove.FrameTransforms``,
``foxglove.SceneUpdate``, ``foxglove.Log``), and the same builders
(:mod:`.scene`) feed its MCAP writer here and its WebSocket server in
:mod:`.live`, so the file and the live view cannot drift apart.

Topics: ``/tf``; ``/lira/objects`` (a box and its name at every frame, moving
with it); ``/lira/candidates`` (the segment's candidate goals as arrows, valid
ones by rank, eliminated ones grey with their reason, and a caption with the
segment, its question and the answer); with a scene ``/lira/groups`` (a
sphere of the grouping radius per group, the goal lira executes as a big blue
arrow); with demonstrations ``/lira/demos`` (one end-effector path at a time);
and ``/lira/log``. Segment k is shown during second k-1 to k of the file and
nothing of another segment is: every update clears its topic and its entities
expire at the end of their span. The demonstrations follow, one after the
other.
"""

from __future__ import annotations

import importlib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import optional_module
from ..geometry.transforms import FloatArray, pq_from_transforms
from . import scene
from .content import SegmentView, ViewContent

INSTALL = 'pip install "lira-cli[view]"'
SECOND = scene.SECOND
#: Where the file's timeline starts (ns): a round date, so the view reads as seconds.
START = 1_767_225_600 * SECOND
#: The topics of the 3D panel, in the file and live.
OBJECTS, CANDIDATES, GROUPS, DEMOS = (
    "/lira/objects",
    "/lira/candidates",
    "/lira/groups",
    "/lira/demos",
)
PROPOSED, LOG = "/lira/proposed", "/lira/log"


def sdk() -> Any:
    """The Foxglove SDK, or a clear error naming the command that installs it."""
    return optional_module("foxglove", "drawing for Foxglove needs the Foxglove SDK", INSTALL)


def transforms(frames: dict[str, FloatArray], base: str, ns: int) -> Any:
    """A FrameTransforms of every frame but the base, each from the base."""
    m = scene.m()
    names = [name for name in frames if name != base]
    if not names:
        return m.FrameTransforms(transforms=[])
    positions, quats = pq_from_transforms(np.stack([frames[name] for name in names]))
    items = []
    for name, (x, y, z), (qx, qy, qz, qw) in zip(
        names, positions.tolist(), quats.tolist(), strict=True
    ):
        items.append(
            m.FrameTransform(
                timestamp=scene.stamp(ns),
                parent_frame_id=base,
                child_frame_id=name,
                translation=m.Vector3(x=x, y=y, z=z),
                rotation=m.Quaternion(x=qx, y=qy, z=qz, w=qw),
            )
        )
    return m.FrameTransforms(transforms=items)


def frame_names(content: ViewContent) -> list[str]:
    """Every frame drawn as an object: the segments' and the demonstrations', base first."""
    names = {content.base: None}
    for segment in content.segments:
        names.update(dict.fromkeys(segment.frames))
    for demo in content.demos:
        names.update(dict.fromkeys(demo.frames))
    return list(names)


def scene_points(content: ViewContent) -> FloatArray:
    """Where things are drawn (base frame, n x 3): what the camera frames."""
    points = [np.zeros(3)]
    for segment in content.segments:
        points += [pose[:3, 3] for pose in segment.frames.values()]
        points += [goal.position for goal in segment.goals if goal.valid]
    for demo in content.demos:
        points += list(demo.ee[:, :3, 3])
    return np.array(points)


def caption_at(points: FloatArray) -> FloatArray:
    """Above the middle of the scene."""
    low, high = points.min(axis=0), points.max(axis=0)
    return np.array([(low[0] + high[0]) / 2, (low[1] + high[1]) / 2, high[2] + 0.15])


def proposed_members(segment: SegmentView) -> str:
    """The members of the group proposed first, as lira names them."""
    chosen = [g for g in segment.groups if g.proposed]
    return ", ".join("+".join(f) for f in chosen[0].members) if chosen else "?"


def segment_line(segment: SegmentView, count: int, with_scene: bool) -> str:
    """What the segment is, and with a scene the question lira asks and the answer taken."""
    valid = [g for g in segment.goals if g.valid]
    said = f"segment {segment.index} of {count} ({segment.action}): {len(valid)} valid of {len(segment.goals)} candidates"
    if not with_scene:
        best = min(valid, key=lambda g: g.rank or 0, default=None)
        return said + (f"; #1 {'+'.join(best.frames)}, the lowest spread" if best else "")
    if segment.asked:
        return (
            said + f"\nlira asks: is the goal at {proposed_members(segment)}? "
            f"answer taken: yes ({len(segment.groups)} groups)"
        )
    return said + f"\nno question: every goal meets at {proposed_members(segment)}"


def segment_updates(
    segment: SegmentView,
    radius: float,
    base: str,
    ns: int,
    words: tuple[str, FloatArray],
    executed: str,
    lifetime: int | None = SECOND,
) -> dict[str, Any]:
    """The SceneUpdates of one segment by topic: candidates (with the caption) and groups.

    Their entities live ``lifetime`` ns (None: until the next update clears them).
    """
    candidates, labels = scene.candidate_entities(segment, base, ns)
    groups, more = scene.group_entities(segment, radius, base, ns, executed)
    merged, top = scene.label_entities(labels + more, base, ns)
    candidates += [merged["candidates"]] if "candidates" in merged else []
    groups += [merged["groups"]] if "groups" in merged else []
    said, at = words
    at = np.array([at[0], at[1], max(float(at[2]), top + scene.LINE)])  # over every label
    candidates.append(scene.caption(said, at, base, ns))
    return {
        CANDIDATES: scene.update(candidates, ns, lifetime),
        GROUPS: scene.update(groups, ns, lifetime),
    }


def _log(ns: int, message: str) -> Any:
    m = scene.m()
    return m.Log(timestamp=scene.stamp(ns), level=m.LogLevel.Info, message=message, name="lira")


def _messages(content: ViewContent) -> Iterator[tuple[str, str, int, Any]]:
    """``(topic, kind, log time ns, message)`` of the whole view, in time order."""
    base = content.base
    with_scene = content.scene is not None
    at = caption_at(scene_points(content))
    yield OBJECTS, "scene", START, scene.objects(frame_names(content), base, START)
    for k, segment in enumerate(content.segments):
        ns = START + k * SECOND
        yield "/tf", "tf", ns, transforms(segment.frames, base, ns)
        said = segment_line(segment, len(content.segments), with_scene)
        updates = segment_updates(
            segment, content.radius, base, ns, (said, at), "the goal lira executes"
        )
        yield CANDIDATES, "scene", ns, updates[CANDIDATES]
        if with_scene:
            yield GROUPS, "scene", ns, updates[GROUPS]
        yield LOG, "log", ns, _log(ns, said.replace("\n", "; "))
    end = START + len(content.segments) * SECOND  # the last segment gets its whole second
    yield LOG, "log", end, _log(end, f"end of the {len(content.segments)} segments")
    start = end + SECOND
    if content.demos:
        yield CANDIDATES, "scene", start, scene.update([], start, None)
        if with_scene:
            yield GROUPS, "scene", start, scene.update([], start, None)
    for d, demo in enumerate(content.demos, start=1):
        ns0 = start
        span = float(demo.times[-1] - demo.times[0]) if len(demo.times) else 0.0
        yield DEMOS, "scene", ns0, scene.path(demo, base, ns0, d, int((span + 1.0) * SECOND))
        source = (
            "its recording" if demo.from_recording else "the poses the task stores at segment ends"
        )
        yield LOG, "log", ns0, _log(ns0, f"demonstration {d} ({demo.name}), from {source}")
        for i, t in enumerate(demo.times):
            ns = ns0 + round(float(t - demo.times[0]) * SECOND)
            frames = {name: poses[i] for name, poses in demo.frames.items()}
            frames["ee"] = demo.ee[i]
            yield "/tf", "tf", ns, transforms(frames, base, ns)
        start = ns0 + int((span + 1.0) * SECOND)


_CHANNELS = {"tf": "FrameTransformsChannel", "scene": "SceneUpdateChannel", "log": "LogChannel"}


def view_topics() -> dict[str, dict[str, Any]]:
    """The 3D panel's settings of every lira topic, of a file or live: one layout for all."""
    shown: dict[str, dict[str, Any]] = {
        t: {"visible": True} for t in (OBJECTS, CANDIDATES, GROUPS, DEMOS)
    }
    # The proposed goal as 5 cm axes (the viewers draw a pose's axes 20 cm long by default).
    shown[PROPOSED] = {"visible": True, "type": "axis", "axisScale": 0.05}
    return shown


def write_view(content: ViewContent, path: Path) -> None:
    """Write the view to an MCAP file (``path`` is replaced; write to a temporary name first)."""
    foxglove = sdk()
    channels_module = importlib.import_module("foxglove.channels")
    context = foxglove.Context()
    writer = foxglove.open_mcap(path, allow_overwrite=True, context=context)
    channels: dict[str, Any] = {}
    try:
        for topic, kind, ns, message in _messages(content):
            if topic not in channels:
                channels[topic] = getattr(channels_module, _CHANNELS[kind])(topic, context=context)
            channels[topic].log(message, log_time=ns)
    finally:
        writer.close()
