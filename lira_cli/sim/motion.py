"""Kinematic pick-and-place demonstrations: end-effector path, gripper width, object poses.

A teacher moves the end-effector through waypoints with minimum-jerk
profiles, closes the gripper on an object (which then moves rigidly with the
end-effector) and opens it at the place pose. Everything is sampled on one
fine timeline; the conventions module resamples it per topic.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..geometry.transforms import (
    FloatArray,
    invert_transforms,
    pq_from_transforms,
    slerp,
    transforms_from_pq,
)

#: Internal sampling rate of the simulation (Hz).
SIM_RATE = 200.0
OPEN_WIDTH = 0.08


def pose(x: float, y: float, z: float, yaw: float = 0.0, down: bool = False) -> FloatArray:
    """A 4x4 pose; ``down`` points z at the table (a top-down gripper)."""
    c, s = np.cos(yaw), np.sin(yaw)
    rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    if down:
        rotation = rotation @ np.diag([1.0, -1.0, -1.0])
    out = np.eye(4)
    out[:3, :3] = rotation
    out[:3, 3] = (x, y, z)
    return out


def translate(offset: tuple[float, float, float]) -> FloatArray:
    """A pure translation."""
    out = np.eye(4)
    out[:3, 3] = offset
    return out


@dataclass
class Timeline:
    """A simulated recording on the internal timeline.

    Attributes:
        times: ``(n,)`` seconds since the epoch.
        ee2base: ``(n, 4, 4)`` end-effector (TCP) poses.
        width: ``(n,)`` gripper width, m.
        objects: Name to ``(n, 4, 4)`` object frame poses in the base.
        joints: ``(n, 7)`` the arm's joint angles, where a physical arm measured them.
    """

    times: FloatArray
    ee2base: FloatArray
    width: FloatArray
    objects: dict[str, FloatArray] = field(default_factory=dict)
    joints: FloatArray | None = None


class Demonstrator:
    """A simulated person demonstrating a task: builds its timeline move by move.

    Args:
        start: Epoch seconds of the first sample.
        home: Initial end-effector pose.
        objects: Initial object poses in the base.
        rng: Random generator for the sensor noise and the teacher's hand.
        speed: How fast (m/s) the hand goes from place to place.
        pace: Every move, hold and press of the gripper takes this many times as long (a
            person leading an arm by hand goes slower than the robot that reproduces it).
    """

    def __init__(
        self,
        start: float,
        home: FloatArray,
        objects: dict[str, FloatArray],
        rng: np.random.Generator,
        speed: float = 0.25,
        pace: float = 1.0,
    ) -> None:
        self.start = start
        self.rng = rng
        self.speed = speed
        self.pace = pace
        self._poses: list[FloatArray] = [home[np.newaxis]]
        self._widths: list[FloatArray] = [np.array([OPEN_WIDTH])]
        self._objects = {name: [p[np.newaxis]] for name, p in objects.items()}
        self._held: tuple[str, FloatArray] | None = None

    @property
    def ee(self) -> FloatArray:
        """Current end-effector pose."""
        return np.asarray(self._poses[-1][-1], dtype=np.float64)

    def object_pose(self, name: str) -> FloatArray:
        """Current pose of an object."""
        return np.asarray(self._objects[name][-1][-1], dtype=np.float64)

    def _extend(self, poses: FloatArray, widths: FloatArray) -> None:
        self._poses.append(poses)
        self._widths.append(widths)
        for name, chunks in self._objects.items():
            if self._held is not None and self._held[0] == name:
                chunks.append(poses @ self._held[1])
            else:
                chunks.append(np.repeat(chunks[-1][-1:], len(poses), axis=0))

    def move(self, target: FloatArray, duration: float | None = None) -> None:
        """Minimum-jerk move of the end-effector to ``target``."""
        start = self.ee
        distance = float(np.linalg.norm(target[:3, 3] - start[:3, 3]))
        duration = duration if duration is not None else max(0.6, 1.5 * distance / self.speed)
        n = max(2, round(duration * self.pace * SIM_RATE))
        u = np.arange(1, n + 1) / n
        s = 10 * u**3 - 15 * u**4 + 6 * u**5
        p0, q0 = pq_from_transforms(start[np.newaxis])
        p1, q1 = pq_from_transforms(target[np.newaxis])
        positions = p0 + s[:, np.newaxis] * (p1 - p0)
        quats = slerp(np.repeat(q0, n, axis=0), np.repeat(q1, n, axis=0), s)
        self._extend(transforms_from_pq(positions, quats), np.full(n, self._widths[-1][-1]))

    def hold(self, duration: float) -> None:
        """Stay still."""
        n = max(1, round(duration * self.pace * SIM_RATE))
        self._extend(np.repeat(self.ee[np.newaxis], n, axis=0), np.full(n, self._widths[-1][-1]))

    def close(self, name: str, object_width: float, duration: float = 0.6) -> None:
        """Close the gripper on ``name`` (which is then carried)."""
        self._gripper(object_width, duration)
        self._held = (name, invert_transforms(self.ee[np.newaxis])[0] @ self.object_pose(name))
        self.hold(0.3)

    def open(self, duration: float = 0.6) -> None:
        """Open the gripper, leaving any carried object where it is."""
        self._held = None
        self._gripper(OPEN_WIDTH, duration)
        self.hold(0.3)

    def _gripper(self, target: float, duration: float) -> None:
        n = max(2, round(duration * self.pace * SIM_RATE))
        u = np.arange(1, n + 1) / n
        widths = self._widths[-1][-1] + (target - self._widths[-1][-1]) * u
        self._extend(np.repeat(self.ee[np.newaxis], n, axis=0), widths)

    def pick(self, name: str, grasp_in_object: FloatArray, object_width: float) -> None:
        """Approach from above, grasp, lift."""
        grasp = self.object_pose(name) @ grasp_in_object
        grasp = grasp @ self._hand_noise()
        above = translate((0.0, 0.0, 0.12)) @ grasp
        self.move(above)
        self.move(grasp, 1.0)
        self.hold(0.2)
        self.close(name, object_width)
        self.move(above, 1.0)

    def place(self, target: FloatArray) -> None:
        """Carry to above ``target`` (an end-effector pose), lower, release, lift a little."""
        target = target @ self._hand_noise()
        above = translate((0.0, 0.0, 0.12)) @ target
        self.move(above)
        self.move(target, 1.0)
        self.hold(0.2)
        self.open()
        self.move(translate((0.0, 0.0, 0.004)) @ self.ee, 0.3)

    def _hand_noise(self) -> FloatArray:
        # The teacher's hand is not a robot: a few millimetres and a degree or so.
        offset = self.rng.normal(0.0, 0.002, 3)
        offset[2] = 0.0
        yaw = self.rng.normal(0.0, 0.01)
        return pose(offset[0], offset[1], 0.0, yaw)

    def timeline(self, sensor_noise: float = 0.0002) -> Timeline:
        """The recorded timeline, with sensor noise on the end-effector and widths."""
        ee2base = np.concatenate(self._poses)
        n = len(ee2base)
        ee2base = ee2base.copy()
        ee2base[:, :3, 3] += self.rng.normal(0.0, sensor_noise * 0.5, (n, 3))
        width = np.concatenate(self._widths) + self.rng.normal(0.0, 0.0001, n)
        objects = {}
        for name, chunks in self._objects.items():
            poses = np.concatenate(chunks).copy()
            poses[:, :3, 3] += self.rng.normal(0.0, sensor_noise, (n, 3))
            objects[name] = poses
        times = self.start + np.arange(n) / SIM_RATE
        return Timeline(times, ee2base, width, objects)
