"""The view as Foxglove messages: written to an MCAP file, or served live during a query.

Uses the official Foxglove SDK (``pip install "lira-cli[view]"``): its typed
messages carry Foxglove's own schemas (``foxglove.FrameTransforms``,
``foxglove.SceneUpdate``, ``foxglove.PosesInFrame``, ``foxglove.Log``), and the
same messages go to its MCAP writer and to its WebSocket server, so the file
and the live view cannot drift apart.

Topics: ``/tf``; per segment ``/lira/segment<k>/candidates`` (every
candidate's goal as an arrow: valid ones coloured by rank, eliminated ones
grey with their reason; a line between a pair's two frames),
``/lira/segment<k>/goals`` (the valid goals) and, with a scene,
``/lira/segment<k>/groups`` (a sphere of the grouping radius around each
group's goal, labelled with its members, and the goal lira executes); per
demonstration ``/lira/demo<d>/path``; and ``/lira/log``. Segment k is shown
at second k of the file, the demonstrations after it, one after the other.
"""

from __future__ import annotations

import importlib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import UsageError
from ..geometry.transforms import FloatArray, pq_from_transforms
from .content import DemoView, Goal, SegmentView, ViewContent

INSTALL = 'pip install "lira-cli[view]"'
SECOND = 1_000_000_000
#: Where the file's timeline starts (ns): a round date, so the view reads as seconds.
START = 1_767_225_600 * SECOND


def sdk() -> Any:
    """The Foxglove SDK, or a clear error naming the command that installs it."""
    try:
        return importlib.import_module("foxglove")
    except ImportError:
        msg = f"drawing for Foxglove needs the Foxglove SDK; install it with: {INSTALL}"
        raise UsageError(msg) from None


def _m() -> Any:
    return importlib.import_module("foxglove.messages")


def _stamp(ns: int) -> Any:
    return _m().Timestamp(sec=ns // SECOND, nsec=ns % SECOND)


def _pose(position: FloatArray, quaternion: FloatArray) -> Any:
    m = _m()
    x, y, z = (float(v) for v in position)
    qx, qy, qz, qw = (float(v) for v in quaternion)
    return m.Pose(
        position=m.Vector3(x=x, y=y, z=z), orientation=m.Quaternion(x=qx, y=qy, z=qz, w=qw)
    )


def _color(rgba: tuple[float, float, float, float]) -> Any:
    r, g, b, a = rgba
    return _m().Color(r=r, g=g, b=b, a=a)


GREY = (0.55, 0.55, 0.55, 0.6)


def rank_color(rank: int | None, count: int) -> tuple[float, float, float, float]:
    """Green for the best ranked valid candidate, towards yellow for the last; grey when eliminated."""
    if rank is None:
        return GREY
    t = 0.0 if count <= 1 else (rank - 1) / (count - 1)
    return (0.1 + 0.8 * t, 0.75, 0.2 * (1 - t), 1.0)


#: Rotates an arrow (which points along its pose's x) onto the goal's z axis, the approach.
_X_TO_Z = np.array([0.0, -np.sqrt(0.5), 0.0, np.sqrt(0.5)])


def _quat_multiply(a: FloatArray, b: FloatArray) -> FloatArray:
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return np.array(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ]
    )


def _transforms(frames: dict[str, FloatArray], base: str, ns: int) -> Any:
    m = _m()
    items = []
    for name, pose in frames.items():
        if name == base:
            continue
        position, quats = pq_from_transforms(pose[None])
        x, y, z = (float(v) for v in position[0])
        qx, qy, qz, qw = (float(v) for v in quats[0])
        items.append(
            m.FrameTransform(
                timestamp=_stamp(ns),
                parent_frame_id=base,
                child_frame_id=name,
                translation=m.Vector3(x=x, y=y, z=z),
                rotation=m.Quaternion(x=qx, y=qy, z=qz, w=qw),
            )
        )
    return m.FrameTransforms(transforms=items)


def _goal_entity(segment: int, goal: Goal, count: int, base: str, ns: int) -> Any:
    m = _m()
    color = _color(rank_color(goal.rank, count))
    arrow = m.ArrowPrimitive(
        pose=_pose(goal.position, _quat_multiply(goal.quaternion, _X_TO_Z)),
        shaft_length=0.06,
        shaft_diameter=0.006,
        head_length=0.02,
        head_diameter=0.014,
        color=color,
    )
    name = "+".join(goal.frames)
    label = f"#{goal.rank} {name}" if goal.valid else f"{name}: {goal.reason or 'eliminated'}"
    text = m.TextPrimitive(
        pose=_pose(goal.position + np.array([0.0, 0.0, 0.03]), np.array([0.0, 0.0, 0.0, 1.0])),
        billboard=True,
        font_size=12.0,
        scale_invariant=True,
        color=color,
        text=label,
    )
    lines = []
    if len(goal.origins) == 2:
        a, b = goal.origins
        lines.append(
            m.LinePrimitive(
                type=m.LinePrimitiveLineType.LineStrip,
                pose=_pose(np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0])),
                thickness=0.003,
                points=[m.Point3(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in (a, b)],
                color=color,
            )
        )
    return m.SceneEntity(
        timestamp=_stamp(ns),
        frame_id=base,
        id=f"segment{segment}/candidate{goal.index}",
        arrows=[arrow],
        texts=[text] if goal.valid or goal.reason else [],
        lines=lines,
        metadata=[
            m.KeyValuePair(key="frames", value=name),
            m.KeyValuePair(key="status", value="valid" if goal.valid else "eliminated"),
        ],
    )


def _groups_entity(segment: SegmentView, radius: float, base: str, ns: int) -> Any:
    m = _m()
    spheres, texts = [], []
    for group in segment.groups:
        color = (0.2, 0.5, 1.0, 0.35) if group.proposed else (0.9, 0.5, 0.1, 0.25)
        spheres.append(
            m.SpherePrimitive(
                pose=_pose(group.position, group.quaternion),
                size=m.Vector3(x=2 * radius, y=2 * radius, z=2 * radius),
                color=_color(color),
            )
        )
        members = ", ".join("+".join(f) for f in group.members)
        texts.append(
            m.TextPrimitive(
                pose=_pose(
                    group.position + np.array([0.0, 0.0, radius + 0.02]),
                    np.array([0.0, 0.0, 0.0, 1.0]),
                ),
                billboard=True,
                font_size=13.0,
                scale_invariant=True,
                color=_color((1.0, 1.0, 1.0, 1.0)),
                text=("proposed: " if group.proposed else "") + members,
            )
        )
    arrows = []
    if segment.executed is not None:
        position, quaternion = segment.executed
        arrows.append(
            m.ArrowPrimitive(
                pose=_pose(position, _quat_multiply(quaternion, _X_TO_Z)),
                shaft_length=0.1,
                shaft_diameter=0.012,
                head_length=0.03,
                head_diameter=0.025,
                color=_color((0.2, 0.5, 1.0, 1.0)),
            )
        )
    return _update(
        f"segment{segment.index}/groups", base, ns, spheres=spheres, texts=texts, arrows=arrows
    )


def _update(entity: str, base: str, ns: int, **primitives: list[Any]) -> Any:
    """A SceneUpdate of one entity in the base frame."""
    m = _m()
    return m.SceneUpdate(
        entities=[m.SceneEntity(timestamp=_stamp(ns), frame_id=base, id=entity, **primitives)]
    )


def _path_update(demo: DemoView, base: str, ns: int, count: int) -> Any:
    m = _m()
    palette = [
        (0.2, 0.6, 1.0, 1.0),
        (1.0, 0.5, 0.1, 1.0),
        (0.3, 0.8, 0.3, 1.0),
        (0.8, 0.3, 0.8, 1.0),
    ]
    points = [m.Point3(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in demo.ee[:, :3, 3]]
    colors = [_color(palette[(int(s) - 1) % len(palette)]) for s in demo.segment_of]
    line = m.LinePrimitive(
        type=m.LinePrimitiveLineType.LineStrip,
        pose=_pose(np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0])),
        thickness=0.004,
        points=points,
        colors=colors,
    )
    spheres, texts = [], []
    for _, kind, position in demo.events:
        color = (0.9, 0.2, 0.2, 1.0) if kind == "grasp" else (0.2, 0.8, 0.3, 1.0)
        spheres.append(
            m.SpherePrimitive(
                pose=_pose(position, np.array([0.0, 0.0, 0.0, 1.0])),
                size=m.Vector3(x=0.02, y=0.02, z=0.02),
                color=_color(color),
            )
        )
        texts.append(
            m.TextPrimitive(
                pose=_pose(position + np.array([0.0, 0.0, 0.03]), np.array([0.0, 0.0, 0.0, 1.0])),
                billboard=True,
                font_size=12.0,
                scale_invariant=True,
                color=_color(color),
                text=kind,
            )
        )
    return _update(f"demo{count}/path", base, ns, lines=[line], spheres=spheres, texts=texts)


def _messages(content: ViewContent) -> Iterator[tuple[str, str, int, Any]]:
    """``(topic, kind, log time ns, message)`` of the whole view, in time order."""
    m = _m()
    base = content.base
    for k, segment in enumerate(content.segments):
        ns = START + k * SECOND
        valid = sum(1 for g in segment.goals if g.valid)
        yield "/tf", "tf", ns, _transforms(segment.frames, base, ns)
        entities = [_goal_entity(segment.index, g, valid, base, ns) for g in segment.goals]
        yield (
            f"/lira/segment{segment.index}/candidates",
            "scene",
            ns,
            m.SceneUpdate(entities=entities),
        )
        goals = [_pose(g.position, g.quaternion) for g in segment.goals if g.valid]
        yield (
            f"/lira/segment{segment.index}/goals",
            "poses",
            ns,
            m.PosesInFrame(timestamp=_stamp(ns), frame_id=base, poses=goals),
        )
        if content.scene is not None:
            yield (
                f"/lira/segment{segment.index}/groups",
                "scene",
                ns,
                _groups_entity(segment, content.radius, base, ns),
            )
        said = f"segment {segment.index} ({segment.action}): {valid} valid of {len(segment.goals)} candidates drawn"
        if content.scene is not None:
            said += f"; {len(segment.groups)} group(s) in {content.scene}" + (
                "; lira asks" if segment.asked else ""
            )
        yield (
            "/lira/log",
            "log",
            ns,
            m.Log(timestamp=_stamp(ns), level=m.LogLevel.Info, message=said, name="lira"),
        )
    start = START + (len(content.segments) + 1) * SECOND
    for d, demo in enumerate(content.demos, start=1):
        ns0 = start
        yield f"/lira/demo{d}/path", "scene", ns0, _path_update(demo, base, ns0, d)
        source = (
            "its recording" if demo.from_recording else "the poses the task stores at segment ends"
        )
        yield (
            "/lira/log",
            "log",
            ns0,
            m.Log(
                timestamp=_stamp(ns0),
                level=m.LogLevel.Info,
                message=f"demonstration {d} ({demo.name}), from {source}",
                name="lira",
            ),
        )
        for i, t in enumerate(demo.times):
            ns = ns0 + round(float(t - demo.times[0]) * SECOND)
            frames = {name: poses[i] for name, poses in demo.frames.items()}
            frames["ee"] = demo.ee[i]
            yield "/tf", "tf", ns, _transforms(frames, base, ns)
        span = float(demo.times[-1] - demo.times[0]) if len(demo.times) else 0.0
        start = ns0 + int((span + 1.0) * SECOND)


_CHANNELS = {
    "tf": "FrameTransformsChannel",
    "scene": "SceneUpdateChannel",
    "poses": "PosesInFrameChannel",
    "log": "LogChannel",
}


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


class LiveView:
    """A Foxglove WebSocket server that shows a query as it goes (``lira query --view``)."""

    def __init__(self, port: int, base: str) -> None:
        foxglove = sdk()
        channels_module = importlib.import_module("foxglove.channels")
        self.context = foxglove.Context()
        try:
            self.server = foxglove.start_server(name="lira query", port=port, context=self.context)
        except RuntimeError as err:
            why = str(err).removeprefix("FoxgloveError: ")
            msg = f"--view-port {port}: the Foxglove server cannot start ({why}); choose another port with --view-port"
            raise UsageError(msg) from None
        self.base = base
        self.tf = channels_module.FrameTransformsChannel("/tf", context=self.context)
        self.groups = channels_module.SceneUpdateChannel("/lira/groups", context=self.context)
        self.goal = channels_module.PosesInFrameChannel("/lira/proposed", context=self.context)
        self.log = channels_module.LogChannel("/lira/log", context=self.context)

    @property
    def address(self) -> str:
        """Where Foxglove connects (Open connection, Foxglove WebSocket)."""
        return f"ws://127.0.0.1:{self.server.port}"

    def publish(self, segment: SegmentView, radius: float, message: str, now: int) -> None:
        """The scene, the groups and the proposed goal of the question being asked."""
        m = _m()
        self.tf.log(_transforms(segment.frames, self.base, now), log_time=now)
        self.groups.log(_groups_entity(segment, radius, self.base, now), log_time=now)
        proposed = [g for g in segment.groups if g.proposed]
        poses = [_pose(g.position, g.quaternion) for g in proposed]
        self.goal.log(
            m.PosesInFrame(timestamp=_stamp(now), frame_id=self.base, poses=poses), log_time=now
        )
        self.log.log(
            m.Log(timestamp=_stamp(now), level=m.LogLevel.Info, message=message, name="lira"),
            log_time=now,
        )

    def stop(self) -> None:
        """Stop the server."""
        self.server.stop()
