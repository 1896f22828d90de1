"""franka_ros's ``cartesian_impedance_example_controller``, as its update law computes a torque.

Per control period (1 kHz):

- the Cartesian error ``e`` of the end-effector against the equilibrium: position
  difference, and the orientation error of ``q_ee^-1 * q_d`` (the shorter way
  round) turned into the base frame and negated;
- ``tau_task = J^T (-K e - D J dq)``, with ``D = 2 sqrt(K)`` (damping ratio 1);
- ``tau_null = (I - J^T J^T+) (k_n (q_n - q) - 2 sqrt(k_n) dq)``, which holds the
  arm's elbow near the configuration it started in (``J^T+`` the controller's damped
  pseudo-inverse);
- ``tau_d = tau_task + tau_null + coriolis``, each joint's change from the last
  command limited to ``delta_tau_max`` (1 Nm a period, ``saturateTorqueRate``);
- then the equilibrium, stiffness and damping move towards their targets by an
  exponential filter (``filter_params`` 0.005 a period): a new equilibrium pose is
  approached over about 0.2 s, never jumped to.

The robot adds gravity itself (libfranka's torque interface is gravity
compensated), as :class:`~.robot.PhysicalPanda` does.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...geometry.transforms import FloatArray

#: The example controller's own constants.
FILTER = 0.005
DELTA_TAU_MAX = 1.0


def _quat_mul(a: FloatArray, b: FloatArray) -> FloatArray:
    """Hamilton product of xyzw quaternions."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return np.array([
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ])  # fmt: skip


@dataclass
class Gains:
    """Stiffness: translational (N/m, 200-600 on a Panda) and rotational (Nm/rad); the
    nullspace stiffness."""

    translational: float = 400.0
    rotational: float = 30.0
    nullspace: float = 0.5


class CartesianImpedance:
    """The controller's state: the filtered equilibrium and gains, the last torque commanded.

    Args:
        position: The end-effector position to start at (the equilibrium).
        orientation: Its orientation (xyzw).
        q_nullspace: The joint configuration the nullspace term holds to.
        gains: The stiffness targets.
    """

    def __init__(
        self, position: FloatArray, orientation: FloatArray, q_nullspace: FloatArray, gains: Gains
    ) -> None:
        self.position_d = np.array(position, dtype=np.float64)
        self.orientation_d = np.array(orientation, dtype=np.float64)
        self.position_target = self.position_d.copy()
        self.orientation_target = self.orientation_d.copy()
        self.q_nullspace = np.array(q_nullspace, dtype=np.float64)
        self.gains_target = gains
        self._stiffness_target = self._stiffness(gains)
        #: The filtered stiffness: the diagonal of franka's 6x6 (translational, rotational).
        self.stiffness = self._stiffness_target.copy()
        self.nullspace = gains.nullspace
        self.tau_last = np.zeros(len(self.q_nullspace))
        self._identity = np.eye(len(self.q_nullspace))

    @staticmethod
    def _stiffness(gains: Gains) -> FloatArray:
        return np.array([gains.translational] * 3 + [gains.rotational] * 3, dtype=np.float64)

    def set_equilibrium(self, position: FloatArray, orientation: FloatArray) -> None:
        """A new equilibrium pose (as from the ``equilibrium_pose`` topic): the target only."""
        self.position_target = np.array(position, dtype=np.float64)
        q = np.array(orientation, dtype=np.float64)
        if float(q @ self.orientation_target) < 0.0:
            q = -q  # as the controller: the same rotation, the shorter way from the last
        self.orientation_target = q / np.linalg.norm(q)

    def set_gains(self, gains: Gains) -> None:
        """New stiffness targets (as from dynamic reconfigure), approached by the filter."""
        self.gains_target = gains
        self._stiffness_target = self._stiffness(gains)

    def torque(
        self,
        q: FloatArray,
        dq: FloatArray,
        jacobian: FloatArray,
        position: FloatArray,
        orientation: FloatArray,
        coriolis: FloatArray,
    ) -> FloatArray:
        """The joint torque for this period (without gravity), then the filters' step."""
        error = np.empty(6)
        error[:3] = position - self.position_d
        qd = self.orientation_d
        if float(qd @ orientation) < 0.0:
            orientation = -orientation
        inverse = np.array([-orientation[0], -orientation[1], -orientation[2], orientation[3]])
        e = _quat_mul(inverse, qd)
        rotation = _rotation(orientation)
        error[3:] = -rotation @ e[:3]
        # K and D = 2 sqrt(K) are diagonal: element-wise products.
        damping = 2.0 * np.sqrt(self.stiffness)
        velocity = jacobian @ dq
        tau_task = jacobian.T @ (-self.stiffness * error - damping * velocity)
        projector = self._identity - jacobian.T @ damped_pinv_of_transpose(jacobian)
        k = self.nullspace
        tau_null = projector @ (k * (self.q_nullspace - q) - 2.0 * np.sqrt(k) * dq)
        tau_d = tau_task + tau_null + coriolis
        tau_d = self.tau_last + np.clip(tau_d - self.tau_last, -DELTA_TAU_MAX, DELTA_TAU_MAX)
        self.tau_last = tau_d
        self._filter()
        return np.asarray(tau_d, dtype=np.float64)

    def _filter(self) -> None:
        a = FILTER
        self.stiffness = a * self._stiffness_target + (1 - a) * self.stiffness
        self.nullspace = a * self.gains_target.nullspace + (1 - a) * self.nullspace
        self.position_d = a * self.position_target + (1 - a) * self.position_d
        q = _slerp(self.orientation_d, self.orientation_target, a)
        self.orientation_d = q


#: The damping of franka_example_controllers' ``pseudoInverse`` (its damped form).
PINV_DAMPING = 0.2


def damped_pinv_of_transpose(jacobian: FloatArray) -> FloatArray:
    """The damped pseudo-inverse of ``J^T`` as franka_example_controllers computes it
    (singular values ``s / (s^2 + 0.2^2)``): ``(J J^T + 0.04 I)^-1 J``, one 6x6 solve."""
    gram = jacobian @ jacobian.T + PINV_DAMPING**2 * np.eye(len(jacobian))
    return np.asarray(np.linalg.solve(gram, jacobian), dtype=np.float64)


def _rotation(q: FloatArray) -> FloatArray:
    x, y, z, w = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])  # fmt: skip


def _slerp(a: FloatArray, b: FloatArray, t: float) -> FloatArray:
    """Eigen's ``slerp``: from ``a`` towards ``b`` by the fraction ``t``."""
    dot = float(a @ b)
    if dot < 0.0:
        b, dot = -b, -dot
    if dot > 1.0 - 1e-9:
        out = a + t * (b - a)
    else:
        theta = np.arccos(dot)
        out = (np.sin((1 - t) * theta) * a + np.sin(t * theta) * b) / np.sin(theta)
    return np.asarray(out / np.linalg.norm(out), dtype=np.float64)


__all__ = ["DELTA_TAU_MAX", "FILTER", "CartesianImpedance", "Gains", "damped_pinv_of_transpose"]
