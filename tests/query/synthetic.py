"""Task models written down by hand, for queries whose numbers a test must control exactly
(candidate goals, variances, statuses), and scene files to query them in."""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

from lira_cli.model import (
    Action,
    Candidate,
    Demonstration,
    DemoRoles,
    DemoSegment,
    Pose,
    Reason,
    Segment,
    TaskModel,
    save_model,
)
from tests.support import fixed_parameters

IDENTITY = (0.0, 0.0, 0.0, 1.0)
BASE = "base"


def candidate(
    frame: str,
    goal: tuple[float, float, float],
    variance: float | None = None,
    reason: Reason | None = None,
) -> Candidate:
    """A single-frame candidate whose goal is ``goal`` in ``frame``, eliminated for ``reason``."""
    return Candidate(
        frames=[frame],
        relative_goal=Pose(position=goal, orientation=IDENTITY),
        variance=variance,
        rotation_spread=None if variance is None else 0.0,
        status="valid" if reason is None else "eliminated",
        reason=reason,
    )


def task(segments: Sequence[tuple[Action, list[Candidate]]], n_demos: int = 1) -> TaskModel:
    """A task of these segments (action at the end, candidates), learned from ``n_demos``
    demonstrations that are only placeholders (every frame at the origin)."""
    frames = [BASE, *sorted({f for _, cs in segments for c in cs for f in c.frames} - {BASE})]
    at_origin = Pose(position=(0.0, 0.0, 0.0), orientation=IDENTITY)
    # The gripper is closed during a segment after a grasp (or before a first release).
    closed = [segments[0][0] == "release"]
    for action, _ in segments[:-1]:
        closed.append(action == "grasp")
    demo_segments = [
        DemoSegment(
            index=k + 1,
            start=float(k),
            end=float(k + 1),
            action_at_end=action,
            gripper_closed=closed[k],
            ee_goal=at_origin,
            frame_poses=dict.fromkeys(frames[1:], at_origin),
        )
        for k, (action, _) in enumerate(segments)
    ]
    demos = [
        Demonstration(
            source=f"demo{d}.bag",
            sha256=f"{d:064x}",
            format="ROS1 bag",
            start_time=100.0 * d,
            duration=float(len(segments)),
            roles=DemoRoles(ee="/ee", gripper="/gripper", frames={f: f"/{f}" for f in frames[1:]}),
            events=[],
            segments=demo_segments,
        )
        for d in range(n_demos)
    ]
    return TaskModel(
        base_frame=BASE,
        frames=frames,
        parameters=fixed_parameters(),
        demonstrations=demos,
        segments=[
            Segment(
                index=k + 1,
                action_at_end=action,
                gripper_closed=closed[k],
                duration=1.0,
                candidates=candidates,
            )
            for k, (action, candidates) in enumerate(segments)
        ],
    )


def task_file(folder: Path, model: TaskModel) -> Path:
    """``model`` saved as ``folder/task.json``."""
    path = folder / "task.json"
    save_model(model, path)
    return path


def scene_file(folder: Path, **xy: tuple[float, float]) -> Path:
    """A scene with each frame at ``(x, y, 0)``, unturned, as ``folder/scene.json``."""
    frames = {
        name: {"position": [x, y, 0.0], "orientation": list(IDENTITY)}
        for name, (x, y) in xy.items()
    }
    path = folder / "scene.json"
    path.write_text(json.dumps({"base_frame": BASE, "frames": frames}))
    return path
