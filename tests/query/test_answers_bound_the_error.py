"""A yes executes a goal within half the grouping distance of every member, and keeps what it
cannot tell apart; a push may point inside the proposed group."""

from __future__ import annotations

import numpy as np

from lira_cli.model import (
    Answer,
    Candidate,
    Demonstration,
    DemoRoles,
    DemoSegment,
    Pose,
    Segment,
    TaskModel,
)
from lira_cli.query import QuerySettings, Resolved, Scene, Session
from lira_cli.sim.motion import pose
from tests.support import fixed_parameters

IDENTITY = (0.0, 0.0, 0.0, 1.0)


def _task(offsets: dict[str, tuple[float, float, float]]) -> TaskModel:
    """One demonstration, one segment whose goal is ``offsets[frame]`` above each frame."""
    frames = ["base", *offsets]
    at_origin = Pose(position=(0.0, 0.0, 0.0), orientation=IDENTITY)
    demo = Demonstration(
        source="demo.bag",
        sha256="0" * 64,
        format="ROS1 bag",
        start_time=0.0,
        duration=1.0,
        roles=DemoRoles(ee="/ee", gripper="/gripper", frames={f: f"/{f}" for f in offsets}),
        events=[],
        segments=[
            DemoSegment(
                index=1,
                start=0.0,
                end=1.0,
                action_at_end="none",
                gripper_closed=False,
                ee_goal=at_origin,
                frame_poses=dict.fromkeys(offsets, at_origin),
            )
        ],
    )
    candidates = [
        Candidate(
            frames=[f],
            relative_goal=Pose(position=offsets.get(f, (0.0, -0.9, 0.0)), orientation=IDENTITY),
            variance=None,
            rotation_spread=None,
            status="valid",
        )
        for f in frames
    ]
    return TaskModel(
        base_frame="base",
        frames=frames,
        parameters=fixed_parameters(),
        demonstrations=[demo],
        segments=[
            Segment(
                index=1,
                action_at_end="none",
                gripper_closed=False,
                duration=1.0,
                candidates=candidates,
            )
        ],
    )


def _scene(**xy: tuple[float, float]) -> Scene:
    return Scene("scene", "base", {name: pose(x, y, 0.0) for name, (x, y) in xy.items()})


def test_a_yes_executes_the_centre_goal_and_keeps_goals_within_the_grouping_distance() -> None:
    # Goals: a at 0, b 2 cm from it (same group), c 4 cm from it (its own group), d far away.
    model = _task(dict.fromkeys("abcd", (0.0, 0.0, 0.01)))
    scene = _scene(a=(0.5, 0.0), b=(0.52, 0.0), c=(0.54, 0.0), d=(0.5, 0.4))
    s = Session(model, scene, QuerySettings(grouping_distance=0.05))

    s.start()
    assert s.pending is not None
    proposed = s.pending
    assert proposed.group[0] == ["a"]
    events = s.answer(Answer(kind="yes"))

    resolved = events[0]
    assert isinstance(resolved, Resolved)
    assert resolved.goal is not None
    # Exactly a's goal, no average of a and b.
    assert np.allclose(resolved.goal.position, (0.5, 0.0, 0.01))
    valid = [c.frames for c in s.model.segments[0].valid()]
    assert valid == [["a"], ["b"], ["c"]]  # within 5 cm of the goal executed: kept
    assert s.model.history[-1].eliminated == [["base"], ["d"]]


def test_a_push_towards_a_member_of_the_proposed_group_is_accepted() -> None:
    # a and b are one group (1.5 cm apart); the teacher means b and pushes towards it.
    model = _task({"a": (0.0, 0.0, 0.01), "b": (0.0, 0.0, 0.01), "d": (0.0, 0.0, 0.01)})
    s = Session(
        model, _scene(a=(0.5, 0.0), b=(0.515, 0.0), d=(0.5, 0.4)), QuerySettings(feedback="push")
    )
    s.start()
    assert s.pending is not None
    assert s.pending.group == [["a"], ["b"]]

    events = s.answer(Answer(kind="push", direction=(1.0, 0.0, 0.0)))

    resolved = events[0]
    assert isinstance(resolved, Resolved)
    assert resolved.group == [["b"]]
    assert resolved.goal is not None
    assert np.allclose(resolved.goal.position, (0.515, 0.0, 0.01))
