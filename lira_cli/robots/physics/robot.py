"""The Panda in MuJoCo under Cartesian impedance control, stepped at 1 kHz, pushed by a hand.

:class:`PhysicalPanda` is the arm as franka_ros drives it: every millisecond
the controller (:mod:`.impedance`) computes a torque from the measured joint
state with MuJoCo's own Jacobian and bias forces, the robot compensates gravity
(MuJoCo's ``gravcomp`` of the arm's bodies, as libfranka's torque interface
does), and physics takes one 1 ms step. A teacher's hand is a force (and torque) at the
hand's centre point, never a pose set by fiat. The external force estimate is
what libfranka's ``O_F_ext_hat_K`` is: the wrench the environment exerts on the
end-effector, in the base frame, from the external joint torques
(``J^T+ tau_ext``), with a bias and noise. The gripper is franka_gripper's:
``grasp(force)`` closes until the fingers hold with that force, ``move(width)``
opens to a width.
"""

from __future__ import annotations

import importlib
import os
from typing import Any

import numpy as np

from ...geometry.transforms import FloatArray
from .impedance import CartesianImpedance, Gains
from .panda import READY_Q, box_name, panda_mjcf

#: Finger position gain (N/m) and damping of a gripper move.
FINGER_GAIN = 2000.0


def _mujoco() -> Any:
    # Headless: a picture (:mod:`.picture`) renders offscreen with EGL, which MuJoCo takes
    # from the environment when it is first imported.
    os.environ.setdefault("MUJOCO_GL", "egl")
    return importlib.import_module("mujoco")


class PhysicalPanda:
    """The simulated arm, its gripper and the objects.

    Args:
        objects: Object frames (top centre) in the base frame.
        gains: The controller's stiffness.
        force_bias: Bias (N) of the external force estimate, in the base frame.
        force_noise: Its noise (N, standard deviation).
        seed: Of the noise.
    """

    def __init__(
        self,
        objects: dict[str, FloatArray],
        gains: Gains | None = None,
        force_bias: FloatArray | None = None,
        force_noise: float = 0.0,
        seed: int = 0,
    ) -> None:
        mj = _mujoco()
        self.mj = mj
        self.model = mj.MjModel.from_xml_string(panda_mjcf(objects))
        self.data = mj.MjData(self.model)
        self.data.qpos[:7] = READY_Q
        mj.mj_forward(self.model, self.data)
        self.tcp = mj.mj_name2id(self.model, mj.mjtObj.mjOBJ_SITE, "tcp")
        self.hand = mj.mj_name2id(self.model, mj.mjtObj.mjOBJ_BODY, "hand")
        self.objects = {
            name: mj.mj_name2id(self.model, mj.mjtObj.mjOBJ_BODY, box_name(name))
            for name in objects
        }
        self.dof = np.arange(7)
        position, orientation = self.ee_pose()
        self.controller = CartesianImpedance(position, orientation, self.q.copy(), gains or Gains())
        self.wrench = np.zeros(6)  # the hand's, at the centre point, in the base frame
        self.force_bias = np.zeros(3) if force_bias is None else np.asarray(force_bias, dtype=float)
        self.force_noise = force_noise
        self.rng = np.random.default_rng(seed)
        self.finger_force: float | None = None  # grasping: closing with this force
        self.finger_width = 0.08  # moving: to this width
        self.time = 0.0
        self._jp = np.zeros((3, self.model.nv))
        self._jr = np.zeros((3, self.model.nv))
        self.tau_ext = np.zeros(7)

    @property
    def q(self) -> FloatArray:
        return np.asarray(self.data.qpos[:7], dtype=np.float64)

    @property
    def dq(self) -> FloatArray:
        return np.asarray(self.data.qvel[:7], dtype=np.float64)

    def ee_pose(self) -> tuple[FloatArray, FloatArray]:
        """The end-effector (the hand's centre point): position and xyzw orientation."""
        position = np.array(self.data.site_xpos[self.tcp])
        wxyz = np.zeros(4)
        self.mj.mju_mat2Quat(wxyz, self.data.site_xmat[self.tcp])
        return position, np.array([wxyz[1], wxyz[2], wxyz[3], wxyz[0]])

    def ee_matrix(self) -> FloatArray:
        """The end-effector as a 4x4 transform in the base frame (``O_T_EE``)."""
        m = np.eye(4)
        m[:3, :3] = np.asarray(self.data.site_xmat[self.tcp]).reshape(3, 3)
        m[:3, 3] = self.data.site_xpos[self.tcp]
        return m

    def jacobian(self) -> FloatArray:
        """The end-effector's 6x7 Jacobian (linear, then angular) in the base frame."""
        self.mj.mj_jacSite(self.model, self.data, self._jp, self._jr, self.tcp)
        return np.vstack([self._jp[:, :7], self._jr[:, :7]])

    def held(
        self,
        position: FloatArray,
        velocity: FloatArray,
        gains: tuple[float, float, float, float],
        rotation: FloatArray | None = None,
    ) -> FloatArray:
        """The wrench of a hand holding the end-effector on a spring-damper: towards
        ``position`` moving at ``velocity`` (m/s), and towards ``rotation`` (3x3) if given;
        ``gains`` the spring's and damper's translational then rotational constants (N/m,
        N s/m, Nm/rad, Nm s/rad). The damper acts on the arm's motion relative to the hand's."""
        k, d, k_r, d_r = gains
        here = self.ee_matrix()
        twist = self.jacobian() @ self.dq
        wrench = np.zeros(6)
        wrench[:3] = k * (np.asarray(position) - here[:3, 3]) - d * (twist[:3] - velocity)
        if rotation is not None:
            # The rotation error as a vector (half the sum of the axes' cross products).
            error = 0.5 * sum(np.cross(here[:3, i], rotation[:3, i]) for i in range(3))
            wrench[3:] = k_r * error - d_r * twist[3:]
        return wrench

    def set_equilibrium(self, position: FloatArray, orientation: FloatArray) -> None:
        """The ``equilibrium_pose`` topic's message."""
        self.controller.set_equilibrium(position, orientation)

    def grasp(self, force: float = 20.0) -> None:
        """franka_gripper's grasp: close until the fingers hold with ``force`` (N)."""
        self.finger_force = float(np.clip(force, 20.0, 70.0))

    def move(self, width: float = 0.08) -> None:
        """franka_gripper's move: open (or close) to ``width`` (m)."""
        self.finger_force = None
        self.finger_width = float(np.clip(width, 0.0, 0.08))

    @property
    def width(self) -> float:
        """The fingers' opening (m)."""
        return float(self.data.qpos[7] + self.data.qpos[8])

    def step(self) -> None:
        """One millisecond: control, the hand's wrench, then physics."""
        mj, data = self.mj, self.data
        jacobian = self.jacobian()
        position, orientation = self.ee_pose()
        # qfrc_bias holds gravity, Coriolis and centrifugal forces; the robot's own gravity
        # compensation (the model's gravcomp) cancels the first, so the controller adds the rest.
        coriolis = np.array(data.qfrc_bias[:7]) - np.array(data.qfrc_gravcomp[:7])
        tau = self.controller.torque(self.q, self.dq, jacobian, position, orientation, coriolis)
        data.ctrl[:7] = tau
        data.qfrc_applied[:] = 0.0
        if np.any(self.wrench):
            mj.mj_applyFT(
                self.model,
                data,
                self.wrench[:3],
                self.wrench[3:],
                position,
                self.hand,
                data.qfrc_applied,
            )
        self._fingers()
        mj.mj_step(self.model, data)
        # The joint torques from outside the arm: the hand's, and every contact's (the weight
        # of a box held, a box pressed on the table).
        self.tau_ext = np.array(data.qfrc_applied[:7]) + np.array(data.qfrc_constraint[:7])
        self.time += self.model.opt.timestep

    def _fingers(self) -> None:
        data = self.data
        each = self.width / 2
        if self.finger_force is not None:
            push = -self.finger_force / 2.0
            data.ctrl[7:9] = push
        else:
            target = self.finger_width / 2
            data.ctrl[7:9] = FINGER_GAIN * (target - each) - 40.0 * np.asarray(data.qvel[7:9])

    def run(self, seconds: float) -> None:
        """Step ``seconds`` of simulated time."""
        for _ in range(round(seconds / self.model.opt.timestep)):
            self.step()

    def external_force(self) -> FloatArray:
        """``O_F_ext_hat_K``'s force: the wrench the environment exerts on the end-effector,
        in the base frame, estimated from the external joint torques, with bias and noise."""
        pinv = np.linalg.pinv(self.jacobian().T, rcond=1e-2)
        estimate = (pinv @ self.tau_ext)[:3] + self.force_bias
        if self.force_noise:
            estimate = estimate + self.rng.normal(0.0, self.force_noise, 3)
        return np.asarray(estimate, dtype=np.float64)

    def object_pose(self, name: str) -> FloatArray:
        """An object's frame (its top centre) in the base frame."""
        body = self.objects[name]
        m = np.eye(4)
        m[:3, :3] = np.asarray(self.data.xmat[body]).reshape(3, 3)
        m[:3, 3] = self.data.xpos[body] + m[:3, :3] @ np.array([0.0, 0.0, 0.025])
        return m


__all__ = ["PhysicalPanda"]
