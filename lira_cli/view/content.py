"""What a picture of a task shows, as arrays: the same for the Foxglove view and the figure.

Per segment, every candidate's goal in the base frame: projected with the
frames' poses of the first demonstration at that segment's end, or, with a
scene, with the scene's poses as lira would meet them (the scene walked
through as a query would, taking every first proposal, so carried objects
move on). With a scene, also the groups of the first question of each segment
and the goal lira would execute. Per demonstration, the end-effector path and
the frames, from the recording when it is still on disk and unchanged, else
the poses the task stores at the segment ends.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..demo.roles import RoleSpec
from ..demo.streams import load_streams
from ..errors import LiraError, Warn
from ..fingerprint import fingerprint
from ..geometry.transforms import FloatArray, pq_from_transforms
from ..model import Answer, Demonstration, Segment, TaskModel, transforms_from_poses
from ..query import Ask, Done, QuerySettings, Resolved, Scene, Session
from ..query.groups import Group
from ..query.placing import project_goals

#: Samples a second of a demonstration's path.
PATH_RATE = 20.0


@dataclass
class Goal:
    """One candidate's goal in the base frame."""

    index: int
    frames: list[str]
    valid: bool
    rank: int | None
    reason: str | None
    position: FloatArray
    quaternion: FloatArray
    #: Origins of the candidate's frames in the base frame (two for a pair).
    origins: list[FloatArray]


@dataclass
class GroupView:
    """A group of the first question of a segment in the scene."""

    members: list[list[str]]
    position: FloatArray
    quaternion: FloatArray
    proposed: bool


@dataclass
class SegmentView:
    """A segment's candidate goals, and with a scene its groups and the goal executed."""

    index: int
    action: str
    frames: dict[str, FloatArray]
    goals: list[Goal]
    groups: list[GroupView] = field(default_factory=list)
    #: The goal lira executes (with a scene): ``(position, quaternion)``.
    executed: tuple[FloatArray, FloatArray] | None = None
    #: The teacher would be asked about this segment in the scene.
    asked: bool = False


@dataclass
class DemoView:
    """One demonstration's end-effector path (base frame) and its frames."""

    name: str
    times: FloatArray
    ee: FloatArray
    segment_of: np.ndarray
    frames: dict[str, FloatArray]
    events: list[tuple[float, str, FloatArray]]
    from_recording: bool


@dataclass
class ViewContent:
    """Everything drawn."""

    base: str
    segments: list[SegmentView]
    demos: list[DemoView]
    radius: float
    scene: str | None = None


def _goals(segment: Segment, frame2base: dict[str, FloatArray], base: str) -> list[Goal]:
    positions, quats, available = project_goals(segment.candidates, frame2base, base)
    valid = sorted(
        (i for i, c in enumerate(segment.candidates) if c.status == "valid"),
        key=lambda i: (segment.candidates[i].variance or 0.0, i),
    )
    rank = {i: r + 1 for r, i in enumerate(valid)}
    poses = {**frame2base, base: np.eye(4)}
    goals = []
    for i, candidate in enumerate(segment.candidates):
        if not available[i]:
            continue
        goals.append(
            Goal(
                index=i,
                frames=list(candidate.frames),
                valid=candidate.status == "valid",
                rank=rank.get(i),
                reason=candidate.reason,
                position=positions[i],
                quaternion=quats[i],
                origins=[poses[f][:3, 3] for f in candidate.frames],
            )
        )
    return goals


def _poses(demo: Demonstration, k: int, base: str) -> dict[str, FloatArray]:
    poses = demo.segments[k].frame_poses
    return {
        base: np.eye(4),
        **dict(zip(poses, transforms_from_poses(list(poses.values())), strict=True)),
    }


def _group(group: Group, proposed: bool) -> GroupView:
    return GroupView(group.frames, group.position, group.quaternion, proposed)


def _walk_scene(model: TaskModel, scene: Scene, settings: QuerySettings) -> list[SegmentView]:
    """The scene as a query meets it, every first proposal taken (on a copy of the task)."""
    session = Session(model, scene, settings)
    first: dict[int, list[GroupView]] = {}
    events = session.start()
    while True:
        for event in events:
            if isinstance(event, Ask) and event.segment not in first:
                proposed = session.proposed
                first[event.segment] = [_group(g, g is proposed) for g in session.groups]
        if any(isinstance(e, Done) for e in events) or session.pending is None:
            break
        events = session.answer(Answer(kind="yes"))
    views = []
    base = model.base_frame
    for k, segment in enumerate(session.model.segments):
        frames = {base: np.eye(4), **(session.scene_at[k] if k < len(session.scene_at) else {})}
        view = SegmentView(
            segment.index, segment.action_at_end, frames, _goals(model.segments[k], frames, base)
        )
        entry = session.plan[k] if k < len(session.plan) else None
        if entry is not None and entry.goal is not None:
            goal = transforms_from_poses([entry.goal])
            position, quats = pq_from_transforms(goal)
            view.executed = (position[0], quats[0])
            view.asked = entry.asked
            view.groups = first.get(segment.index) or [
                GroupView(entry.frames, position[0], quats[0], proposed=True)
            ]
        views.append(view)
    return views


def question_view(session: Session, event: Ask | Resolved) -> SegmentView:
    """The scene, the groups and the proposed goal of the question (or resolution) ``event``."""
    base = session.model.base_frame
    frames = {base: np.eye(4), **session.world.poses}
    segment = session.model.segments[event.segment - 1]
    view = SegmentView(event.segment, segment.action_at_end, frames, [])
    if isinstance(event, Ask):
        proposed = session.proposed
        view.groups = [_group(g, g is proposed) for g in session.groups]
        view.asked = True
    elif event.goal is not None and event.group is not None:
        position, quats = pq_from_transforms(transforms_from_poses([event.goal]))
        view.groups = [GroupView(event.group, position[0], quats[0], proposed=True)]
    chosen = [g for g in view.groups if g.proposed]
    if chosen:
        view.executed = (chosen[0].position, chosen[0].quaternion)
    return view


def _demo_from_recording(model: TaskModel, demo: Demonstration) -> DemoView | None:
    path = Path(demo.source)
    if not path.exists() or fingerprint(path) != demo.sha256:
        return None
    frames = [f"{name}={source}" for name, source in demo.roles.frames.items()]
    spec = RoleSpec(demo.roles.ee, demo.roles.gripper, frames, model.base_frame)
    max_gap = model.parameters.max_gap
    streams = load_streams(path, spec, max_gap)
    times = np.arange(streams.start, streams.end, 1.0 / PATH_RATE)
    ee = streams.ee.transforms(times, max_gap)
    tracks = {name: track.transforms(times, max_gap) for name, track in streams.frames.items()}
    return DemoView(
        Path(demo.source).name,
        times - streams.start,
        ee,
        _segment_of(demo, times - streams.start),
        tracks,
        _events(demo, times - streams.start, ee),
        from_recording=True,
    )


def _segment_of(demo: Demonstration, times: FloatArray) -> np.ndarray:
    ends = np.array([s.end for s in demo.segments])
    return np.minimum(np.searchsorted(ends, times), len(ends) - 1) + 1


def _events(
    demo: Demonstration, times: FloatArray, ee: FloatArray
) -> list[tuple[float, str, FloatArray]]:
    events: list[tuple[float, str, FloatArray]] = []
    for event in demo.events:
        nearest = int(np.argmin(np.abs(times - event.time))) if len(times) else 0
        events.append((event.time, event.kind, ee[nearest, :3, 3]))
    return events


def _demo_from_task(model: TaskModel, demo: Demonstration) -> DemoView:
    times = np.array([s.end for s in demo.segments])
    ee = transforms_from_poses([s.ee_goal for s in demo.segments])
    names = list(demo.segments[0].frame_poses) if demo.segments else []
    frames = {
        name: transforms_from_poses([s.frame_poses[name] for s in demo.segments]) for name in names
    }
    segment_of = np.array([s.index for s in demo.segments])
    return DemoView(
        Path(demo.source).name, times, ee, segment_of, frames, _events(demo, times, ee), False
    )


def view_content(
    model: TaskModel,
    scene: Scene | None = None,
    settings: QuerySettings | None = None,
    *,
    demos: bool = True,
    warn: Warn = lambda _: None,
) -> ViewContent:
    """What to draw of ``model`` (in ``scene``, when given).

    Raises:
        SceneError: The scene does not fit the task (as in ``lira query``).
    """
    settings = settings or QuerySettings()
    base = model.base_frame
    if scene is not None:
        segments = _walk_scene(model, scene, settings)
    else:
        first = model.demonstrations[0]
        segments = [
            SegmentView(
                s.index, s.action_at_end, (poses := _poses(first, k, base)), _goals(s, poses, base)
            )
            for k, s in enumerate(model.segments)
        ]
    drawn = []
    for demo in model.demonstrations if demos else []:
        try:
            view = _demo_from_recording(model, demo)
        except LiraError as err:
            warn(f"{demo.source}: drawn from the poses the task stores ({err.message})")
            view = None
        if view is None:
            view = _demo_from_task(model, demo)
        drawn.append(view)
    return ViewContent(
        base, segments, drawn, settings.group_radius, scene.source if scene else None
    )
