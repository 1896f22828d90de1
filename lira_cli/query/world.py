"""The scene as a query moves on: a grasped frame is carried with the end-effector and
stays where it is released."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..geometry.transforms import FloatArray, invert_transforms
from ..model import Pose, Segment, transforms_from_poses


@dataclass
class _Carried:
    frame: str
    frame_in_ee: FloatArray


@dataclass
class World:
    """Frame poses of the scene, in the base frame, as segments are resolved.

    A frame that moves gets a new array: the arrays of ``poses`` are never changed in
    place, so copies of the world (a rule's look-ahead) and snapshots of its poses share
    them.

    Attributes:
        poses: ``(4, 4)`` pose of every frame whose place is known.
        notes: Warnings for the teacher (a frame whose place a skipped segment made unknown).
    """

    poses: dict[str, FloatArray]
    notes: list[str] = field(default_factory=list)
    _carried: list[_Carried] = field(default_factory=list)

    @property
    def carried(self) -> list[str]:
        """Frames in the gripper."""
        return [c.frame for c in self._carried]

    def copy(self) -> World:
        """A world to move on as if (a rule's look-ahead), with notes of its own."""
        return World(dict(self.poses), notes=[], _carried=list(self._carried))

    def free_poses(self) -> dict[str, FloatArray]:
        """Poses of the frames not in the gripper: the ones goals can be relative to."""
        carried = set(self.carried)
        return {f: p for f, p in self.poses.items() if f not in carried}

    def observe(self, poses: dict[str, FloatArray]) -> None:
        """Take the frames' poses as observed (live): every known frame not in the gripper."""
        carried = set(self.carried)
        for frame, pose in poses.items():
            if frame in self.poses and frame not in carried:
                self.poses[frame] = pose

    def advance(
        self, segment: Segment, following: Segment | None, goal_pose: Pose | None
    ) -> list[str]:
        """Execute a segment's goal (None: skipped): grasp or release at its end.

        Args:
            segment: The segment just resolved.
            following: The next segment, whose ``manipulated`` prior names what is grasped.
            goal_pose: The goal executed, or None when the segment was skipped.

        Returns:
            The frames grasped or released.
        """
        goal = transforms_from_poses([goal_pose])[0] if goal_pose is not None else None
        moved: list[str] = []
        if segment.action_at_end == "grasp":
            moved = self._grasped(following, goal)
            for frame in moved:
                if goal is None:
                    self.notes.append(
                        f"segment {segment.index} was skipped: where {frame} is from now on is unknown"
                    )
                    self.poses.pop(frame, None)
                else:
                    self._carried.append(
                        _Carried(frame, invert_transforms(goal[np.newaxis])[0] @ self.poses[frame])
                    )
        elif segment.action_at_end == "release":
            moved = self.carried
            for carried in self._carried:
                if goal is None:
                    self.notes.append(
                        f"segment {segment.index} was skipped: where {carried.frame} was put is unknown"
                    )
                    self.poses.pop(carried.frame, None)
                else:
                    self.poses[carried.frame] = goal @ carried.frame_in_ee
            self._carried = []
        return moved

    def _grasped(self, following: Segment | None, goal: FloatArray | None) -> list[str]:
        """What a grasp takes: what the demonstrations carried next, else the nearest free frame."""
        if following is not None:
            learned = [
                f
                for prior in following.priors
                if prior.name == "manipulated"
                for f in prior.frames
                if f in self.poses
            ]
            if learned:
                return learned
        if goal is None or not self.poses:
            return []
        names = list(self.free_poses())
        if not names:
            return []
        origins = np.array([self.poses[n][:3, 3] for n in names])
        return [names[int(np.argmin(np.linalg.norm(origins - goal[:3, 3], axis=1)))]]
