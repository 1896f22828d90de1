"""The physical Panda as the simulated robot's arm: goals, actions and the teacher's hand in,
the end-effector, fingers, objects and force estimate out, every control period.

:class:`~lira_cli.robots.robot.SimRobot` made with ``physics=True`` steps this
instead of its kinematic arm. The scripted teacher's touch becomes a force at
the hand: a push's profile (up to :data:`~lira_cli.robots.hands.PUSH_DEPTH`) is
scaled to :data:`PUSH_FORCE` at its peak; a move is the hand holding the
end-effector on a stiff spring (:data:`HAND_STIFFNESS`) towards where it
means, so the arm's own stiffness pulls against it as it would a person's.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import replace
from typing import Any

import numpy as np

from ...geometry.transforms import FloatArray, pq_from_transforms
from ..hands import PUSH_DEPTH, Touch
from .impedance import Gains
from .robot import PhysicalPanda
from .scene import SceneChannel

#: The teacher's push at its peak (N), and the hand's stiffness (N/m) and damping (N s/m) when
#: it moves the arm.
PUSH_FORCE = 10.0
HAND_STIFFNESS = 2000.0
HAND_DAMPING = 80.0
#: Seconds the arm settles at its first equilibrium before the robot is served.
SETTLE = 2.0
#: The grasp force (N) of franka_gripper's grasp action lira's ``grasp`` stands for.
GRASP_FORCE = 20.0


class PhysicalArm:
    """The physical arm behind the simulated robot's server.

    Args:
        objects: Object frames (top centre) in the base frame.
        home: The end-effector's first equilibrium.
        gains: The controller's stiffness.
        force_bias: Bias (N) of the external force estimate.
        force_noise: Its noise (N).
    """

    def __init__(
        self,
        objects: dict[str, FloatArray],
        home: FloatArray,
        gains: Gains | None = None,
        force_bias: FloatArray | None = None,
        force_noise: float = 0.0,
        seed: int = 0,
    ) -> None:
        self.gains = gains or Gains()
        self.panda = PhysicalPanda(objects, self.gains, force_bias, force_noise, seed)
        #: The hand's force on the arm (N), each control period: (simulated time, size).
        self.hand: list[tuple[float, float]] = []
        self._held_at: FloatArray | None = None
        self._held_time = 0.0
        self.goal(home)
        self.panda.run(SETTLE)

    def goal(self, transform: FloatArray) -> None:
        """A new equilibrium pose."""
        p, q = pq_from_transforms(np.asarray(transform)[np.newaxis])
        self.panda.set_equilibrium(p[0], q[0])

    def act(self, action: str) -> None:
        """``grasp`` (franka_gripper's grasp) or ``release`` (a move to open); ``comply`` and
        ``stiff`` as a lab's node turns them into the controller's dynamic reconfigure: the
        translational stiffness (and with it the damping) to zero, and back."""
        if action == "grasp":
            self.panda.grasp(GRASP_FORCE)
        elif action == "release":
            self.panda.move(0.08)
        elif action == "comply":
            self.panda.controller.set_gains(replace(self.gains, translational=0.0))
        elif action == "stiff":
            self.panda.controller.set_gains(self.gains)

    def at_rest(self) -> bool:
        """The equilibrium has reached its target and the arm has stopped there."""
        c = self.panda.controller
        settled = np.linalg.norm(c.position_target - c.position_d) < 1e-3
        return bool(settled and np.linalg.norm(self.panda.jacobian()[:3] @ self.panda.dq) < 0.01)

    def touched(self, touch: Touch) -> None:
        """The teacher's hand on the arm from now on, as a force at the hand."""
        wrench = np.zeros(6)
        if touch.held_at is not None:
            last = self._held_at if self._held_at is not None else touch.held_at
            hand_velocity = (touch.held_at - last) / max(self.panda.time - self._held_time, 1e-9)
            self._held_at, self._held_time = np.array(touch.held_at), self.panda.time
            gains = (HAND_STIFFNESS, HAND_DAMPING, 0.0, 0.0)
            wrench = self.panda.held(np.asarray(touch.held_at), hand_velocity, gains)
            force = float(np.linalg.norm(wrench[:3]))
            if touch.most is not None and force > touch.most:
                wrench[:3] *= touch.most / force
        else:
            self._held_at = None
            wrench[:3] = PUSH_FORCE / PUSH_DEPTH * np.asarray(touch.offset)
        self.panda.wrench = wrench
        self.hand.append((self.panda.time, float(np.linalg.norm(wrench[:3]))))

    def contacts(self, above: float = 1.0) -> list[tuple[float, float, float]]:
        """Each time the teacher's hand was on the arm (its force above ``above`` N): start and
        end (simulated s) and the largest force (N)."""
        out: list[tuple[float, float, float]] = []
        start: float | None = None
        peak = 0.0
        for t, size in [*self.hand, (float("inf"), 0.0)]:
            if size > above:
                start = t if start is None else start
                peak = max(peak, size)
            elif start is not None:
                out.append((start, t, peak))
                start, peak = None, 0.0
        return out

    def scene(self, context: Any, frame: str) -> SceneChannel:
        """The arm, the table and the boxes for Foxglove, on ``context``'s server."""
        return SceneChannel(context, frame, self.panda)

    def run(self, seconds: float) -> None:
        """Step the physics ``seconds`` (control at 1 kHz)."""
        self.panda.run(seconds)

    def joints(self) -> dict[str, list[float]]:
        """FrankaState's joint fields: measured ``q`` and ``dq``; ``tau_J_d`` the torque
        commanded (gravity apart, as libfranka takes it); ``tau_J`` the link-side torque, what the
        model expects (the command and gravity) plus ``tau_ext_hat_filtered``, which libfranka
        defines as their difference."""
        p = self.panda
        commanded = np.asarray(p.data.ctrl[:7], dtype=np.float64)
        gravity = np.asarray(p.data.qfrc_gravcomp[:7], dtype=np.float64)
        return {
            "q": p.q.tolist(),
            "dq": p.dq.tolist(),
            "tau_J_d": commanded.tolist(),
            "tau_J": (commanded + gravity + p.tau_ext).tolist(),
            "tau_ext_hat_filtered": p.tau_ext.tolist(),
        }

    def state(
        self, names: Iterable[str]
    ) -> tuple[FloatArray, float, dict[str, FloatArray], FloatArray]:
        """The end-effector, the fingers' width, every object's frame, the force estimate."""
        objects = {name: self.panda.object_pose(name) for name in names}
        return self.panda.ee_matrix(), self.panda.width, objects, self.panda.external_force()


__all__ = ["GRASP_FORCE", "HAND_STIFFNESS", "PUSH_FORCE", "PhysicalArm"]
