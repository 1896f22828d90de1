"""Relations that mean the same in every segment: the vocabulary of rule questions.

A relation names, per segment, the frame that plays one role there, read from
what the demonstrations recorded (the gripper events, the frames carried, the
frames' poses at every segment end), so that it can be said once for several
segments. They are the paper's priors (section 3) given names:

- ``released-on``: the frame the released object rested on when it was let
  go (the nearest frame whose origin lay below the released object's,
  within :data:`REST_RADIUS`, the same in every demonstration): the
  distance-to-origin prior of a place;
- ``grasped``: the frame a grasp takes (the one carried next): the
  manipulation prior;
- ``last-moved``: the frame grasped or released at the end of the segment
  before: temporal consistency;
- ``next-grasped``: the frame the next grasp takes: temporal consistency,
  looking ahead;
- ``frame:NAME``: the same frame in every segment (the robot base, a tray
  that every object goes on).

A relation describes the candidate on the frame it names. A rule groups
segments whose goals lie the same way relative to the frames one relation
names (:mod:`.rules` checks that the relative goals agree): "every box goes
on the box it was put on in the demonstration", not merely "every goal is
near some box".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model import Segment, TaskModel

#: A released object rested on a frame whose origin lay below its own, at most this far (m).
REST_RADIUS = 0.15

#: What each role says in a question: "segments 2 and 4: the goal ... : box_2, box_4".
PHRASES = {
    "released-on": "the goal on the object each released object was put on in the demonstration",
    "grasped": "the grasp of the object each segment carries next, as demonstrated",
    "last-moved": "the goal at the object moved in the segment before each, as demonstrated",
    "next-grasped": "the goal at the object grasped next after each, as demonstrated",
    "frame": "the goal at the same place relative to {frame} in each",
}


@dataclass(frozen=True)
class Relation:
    """One role and the frame it names in each segment where it names one.

    Attributes:
        role: A key of :data:`PHRASES`.
        picks: Segment index (1-based) to the frame the role names there.
        frame: For the role ``frame``, the frame.
    """

    role: str
    picks: dict[int, str]
    frame: str | None = None

    @property
    def name(self) -> str:
        """``released-on``, or ``frame:tray``."""
        return f"frame:{self.frame}" if self.frame is not None else self.role

    @property
    def description(self) -> str:
        """What the relation says in a question."""
        return PHRASES[self.role].format(frame=self.frame)


def _carried(segment: Segment) -> list[str]:
    return [f for p in segment.priors if p.name == "manipulated" for f in p.frames]


def _one(frames: list[str]) -> str | None:
    return frames[0] if len(set(frames)) == 1 else None


def _rested_on(model: TaskModel, k: int, released: str) -> str | None:
    """The frame the released object rested on at the end of segment ``k`` (0-based), the
    same in every demonstration; None when there is none or the demonstrations disagree."""
    found = set()
    carried = set(_carried(model.segments[k]))
    for demo in model.demonstrations:
        poses = demo.segments[k].frame_poses
        if released not in poses:
            return None
        top = np.array(poses[released].position)
        best, nearest = None, REST_RADIUS
        for name, pose in poses.items():
            origin = np.array(pose.position)
            if name in carried or origin[2] >= top[2] - 1e-3:
                continue
            distance = float(np.linalg.norm(top - origin))
            if distance <= nearest:
                best, nearest = name, distance
        found.add(best)
    return found.pop() if len(found) == 1 and None not in found else None


def relations(model: TaskModel) -> list[Relation]:
    """Every relation of the task's vocabulary that names a frame in two segments or more."""
    segments = model.segments
    n = len(segments)
    grasped = {
        k: g
        for k in range(n - 1)
        if segments[k].action_at_end == "grasp" and (g := _one(_carried(segments[k + 1])))
    }
    released = {
        k: r
        for k in range(n)
        if segments[k].action_at_end == "release" and (r := _one(_carried(segments[k])))
    }
    picks: dict[str, dict[int, str]] = {role: {} for role in PHRASES if role != "frame"}
    for k in range(n):
        if k in grasped:
            picks["grasped"][k + 1] = grasped[k]
        if k in released and (under := _rested_on(model, k, released[k])) is not None:
            picks["released-on"][k + 1] = under
        before = grasped.get(k - 1) or released.get(k - 1)
        if before is not None:
            picks["last-moved"][k + 1] = before
        following = next((grasped[j] for j in range(k + 1, n) if j in grasped), None)
        if following is not None:
            picks["next-grasped"][k + 1] = following
    found = [Relation(role, chosen) for role, chosen in picks.items() if len(chosen) >= 2]
    found += [
        Relation("frame", {s.index: frame for s in segments}, frame=frame) for frame in model.frames
    ]
    return found
