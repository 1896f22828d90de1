"""The physical robot as Foxglove sees it: every geom of the MuJoCo model (the arm's links,
its hand and fingers, the table, the boxes) as a primitive of one ``foxglove.SceneUpdate``,
and lira's last goal as a translucent green sphere, in the robot's base frame.

The simulated robot logs it on :data:`TOPIC` (protobuf, the SDK's own schema) at
:data:`RATE`, beside its ROS topics; Foxglove's 3D panel draws it. The geoms' poses are
MuJoCo's own (``geom_xpos``, ``geom_xmat``), so what is drawn is what the physics simulates.
"""

from __future__ import annotations

import importlib
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from ...geometry.transforms import FloatArray
from .robot import PhysicalPanda

TOPIC = "/sim/scene"
#: Updates a second.
RATE = 10.0
#: MuJoCo's geom types (``mjtGeom``) drawn, by the primitive that draws them.
SPHERE, CAPSULE, CYLINDER, BOX = 2, 3, 5, 6
GOAL_RADIUS = 0.01


class SceneChannel:
    """A ``SceneUpdate`` channel of a robot's server, logged at :data:`RATE` at most."""

    def __init__(self, context: Any, frame: str, panda: PhysicalPanda) -> None:
        self.messages = importlib.import_module("foxglove.messages")
        channels = importlib.import_module("foxglove.channels")
        self.channel = channels.SceneUpdateChannel(TOPIC, context=context)
        self.frame, self.panda = frame, panda
        self._next = 0.0

    def log(self, t: float, goal: FloatArray | None) -> None:
        """The scene, stamped ``t`` (s), if one is due (nothing is built unheard)."""
        if t < self._next or not self.channel.has_sinks():
            return
        self._next = t + 1.0 / RATE
        self.channel.log(self.update(t, goal))

    def update(self, t: float, goal: FloatArray | None) -> Any:
        """One ``SceneUpdate``: the entity ``robot`` (the model's geoms) and ``goal``."""
        m, model, data = self.messages, self.panda.model, self.panda.data
        ns = round(t * 1e9)
        stamp = m.Timestamp(sec=ns // 1_000_000_000, nsec=ns % 1_000_000_000)
        kinds = np.asarray(model.geom_type)
        sizes = np.asarray(model.geom_size)
        quats = Rotation.from_matrix(np.asarray(data.geom_xmat).reshape(-1, 3, 3)).as_quat()
        shapes: dict[str, list[Any]] = {"cubes": [], "cylinders": [], "spheres": []}
        for i, kind in enumerate(kinds):
            r, g, b, a = map(float, model.geom_rgba[i])
            color = m.Color(r=r, g=g, b=b, a=a)
            matrix = np.asarray(data.geom_xmat[i]).reshape(3, 3)
            for key, primitive in _primitives(
                m, int(kind), sizes[i], data.geom_xpos[i], matrix, quats[i], color
            ):
                shapes[key].append(primitive)
        entities = [m.SceneEntity(timestamp=stamp, frame_id=self.frame, id="robot", **shapes)]
        if goal is not None:
            ball = m.Vector3(x=2 * GOAL_RADIUS, y=2 * GOAL_RADIUS, z=2 * GOAL_RADIUS)
            at = m.Pose(
                position=m.Vector3(x=float(goal[0]), y=float(goal[1]), z=float(goal[2])),
                orientation=m.Quaternion(x=0.0, y=0.0, z=0.0, w=1.0),
            )
            green = m.Color(r=0.1, g=0.8, b=0.2, a=0.5)
            sphere = m.SpherePrimitive(pose=at, size=ball, color=green)
            entities.append(
                m.SceneEntity(timestamp=stamp, frame_id=self.frame, id="goal", spheres=[sphere])
            )
        return m.SceneUpdate(entities=entities)


def _primitives(
    m: Any, kind: int, size: FloatArray, position: FloatArray, matrix: FloatArray,
    quat: FloatArray, color: Any,
) -> list[tuple[str, Any]]:  # fmt: skip
    """The primitives that draw one geom (a capsule: a cylinder and two balls)."""
    x, y, z, w = map(float, quat)

    def pose(offset: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> Any:
        px, py, pz = map(float, position + matrix @ np.asarray(offset))
        return m.Pose(
            position=m.Vector3(x=px, y=py, z=pz), orientation=m.Quaternion(x=x, y=y, z=z, w=w)
        )

    radius, half = float(size[0]), float(size[1])
    ball = m.Vector3(x=2 * radius, y=2 * radius, z=2 * radius)
    if kind == BOX:
        extent = m.Vector3(x=2 * radius, y=2 * half, z=2 * float(size[2]))
        return [("cubes", m.CubePrimitive(pose=pose(), size=extent, color=color))]
    if kind == SPHERE:
        return [("spheres", m.SpherePrimitive(pose=pose(), size=ball, color=color))]
    if kind not in (CYLINDER, CAPSULE):
        return []
    extent = m.Vector3(x=2 * radius, y=2 * radius, z=2 * half)
    body = m.CylinderPrimitive(
        pose=pose(), size=extent, bottom_scale=1.0, top_scale=1.0, color=color
    )
    ends = [
        ("spheres", m.SpherePrimitive(pose=pose((0.0, 0.0, end)), size=ball, color=color))
        for end in ((-half, half) if kind == CAPSULE else ())
    ]
    return [("cylinders", body), *ends]


__all__ = ["RATE", "TOPIC", "SceneChannel"]
