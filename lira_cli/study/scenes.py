"""New scenes for a task, made from the frame poses of its first demonstration.

Every scene starts from where the frames were when the first demonstration
began (their poses at the end of its first segment, before anything was
moved) and changes it one of four ways, drawn at random:

- ``moved``: every object moves up to :data:`SHIFT` in x and y and turns up
  to :data:`TURN` about z;
- ``swapped``: the objects move a little, and two of them trade places;
- ``stacked``: the objects move, and one is put on top of another;
- ``coinciding``: the objects move, and one takes another's exact pose.

Frames higher than :data:`FIXED_HEIGHT` above the base (a camera on its
mount) are objects of no one's hand: they stay where they were.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from ..geometry.transforms import FloatArray
from ..model import TaskModel, transforms_from_poses
from ..query import Scene

#: Largest move of an object in x and y (m).
SHIFT = 0.15
#: Largest turn of an object about z (rad).
TURN = 0.6
#: Frames above this height (m) in the base frame are fixed.
FIXED_HEIGHT = 0.3
#: Height of a stacked object above the one it stands on (m).
STACK_HEIGHT = 0.05
KINDS = ("moved", "swapped", "stacked", "coinciding")


@dataclass(frozen=True)
class Generated:
    """A generated scene and how it was made."""

    kind: str
    scene: Scene


def _turned(pose: FloatArray, dx: float, dy: float, yaw: float) -> FloatArray:
    c, s = np.cos(yaw), np.sin(yaw)
    turn = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    out: FloatArray = pose.copy()
    out[:3, :3] = turn @ pose[:3, :3]
    out[:2, 3] += (dx, dy)
    return out


def random_scenes(model: TaskModel, count: int, seed: int) -> Iterator[Generated]:
    """``count`` scenes of the task, a pure function of ``seed``."""
    rng = np.random.default_rng(seed)
    first = model.demonstrations[0].segments[0].frame_poses
    names = [f for f in model.frames[1:] if f in first]
    start = dict(zip(names, transforms_from_poses([first[f] for f in names]), strict=True))
    movable = [f for f in names if start[f][2, 3] <= FIXED_HEIGHT]
    for number in range(count):
        kind = KINDS[int(rng.integers(len(KINDS)))] if len(movable) > 1 else "moved"
        small = kind == "swapped"
        poses = dict(start)
        for f in movable:
            shift = 0.02 if small else SHIFT
            dx, dy = rng.uniform(-shift, shift, size=2)
            poses[f] = _turned(start[f], float(dx), float(dy), float(rng.uniform(-TURN, TURN)))
        if kind != "moved":
            a, b = (movable[int(i)] for i in rng.choice(len(movable), size=2, replace=False))
            if kind == "swapped":
                poses[a][:2, 3], poses[b][:2, 3] = poses[b][:2, 3].copy(), poses[a][:2, 3].copy()
            elif kind == "stacked":
                poses[a] = poses[b].copy()
                poses[a][2, 3] += STACK_HEIGHT
            else:
                poses[a] = poses[b].copy()
        source = f"simulated scene {number + 1} ({kind})"
        yield Generated(kind, Scene(source, model.base_frame, poses))
