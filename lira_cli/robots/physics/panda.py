"""A Franka Emika Panda with its hand as a MuJoCo model, built from the published parameters.

The kinematics are Franka's published modified Denavit-Hartenberg parameters
(:data:`DH`: a, d, alpha of each joint, then the flange), the inertial
parameters those of the published dynamic identification that MuJoCo
Menagerie's ``franka_emika_panda`` carries too (:data:`INERTIA`, in each link's
own frame). Links are capsules between the joint origins (no meshes: nothing
to ship or download); the arm's links do not collide (its own controller keeps
it off the table), the hand and fingers do. The arm is torque-controlled:
a motor per joint, its torque limits Franka's (87 Nm, 12 Nm for joints 5-7).
The fingers are two slide joints with a force motor each, as franka_gripper
drives them. Boxes are free bodies on a table. The finger pads and the boxes
have stiff contacts (a 4 ms time constant, MuJoCo's default being 20 ms): with
the default, a box held with 20 N crept 4 mm along the pads as the arm crossed
the table at 1 m/s, and a box placed by its hand landed up to 1 cm off.
"""

from __future__ import annotations

import math

import numpy as np

from ...geometry.transforms import FloatArray, pq_from_transforms

#: Modified DH parameters (a, d, alpha) of joints 1-7, then the flange (Franka's documentation).
DH = (
    (0.0, 0.333, 0.0),
    (0.0, 0.0, -math.pi / 2),
    (0.0, 0.316, math.pi / 2),
    (0.0825, 0.0, math.pi / 2),
    (-0.0825, 0.384, -math.pi / 2),
    (0.0, 0.0, math.pi / 2),
    (0.088, 0.0, math.pi / 2),
    (0.0, 0.107, 0.0),
)
#: Mass (kg), centre of mass (m) and inertia (ixx iyy izz ixy ixz iyz, kg m^2) of links 1-7.
INERTIA = (
    (4.970684, (0.003875, 0.002081, -0.04762), (0.70337, 0.70661, 0.009117, -0.000139, 0.006772, 0.019169)),
    (0.646926, (-0.003141, -0.02872, 0.003495), (0.007962, 0.02811, 0.025995, -0.003925, 0.010254, 0.000704)),
    (3.228604, (0.027518, 0.039252, -0.066502), (0.037242, 0.036155, 0.01083, -0.004761, -0.011396, -0.012805)),
    (3.587895, (-0.05317, 0.104419, 0.027454), (0.025853, 0.019552, 0.028323, 0.007796, -0.001332, 0.008641)),
    (1.225946, (-0.011953, 0.041065, -0.038437), (0.035549, 0.029474, 0.008627, -0.002117, -0.004037, 0.000229)),
    (1.666555, (0.060149, -0.014117, -0.010517), (0.001964, 0.004354, 0.005433, 0.000109, -0.001158, 0.000341)),
    (0.735522, (0.010517, -0.004252, 0.061597), (0.012516, 0.010027, 0.004815, -0.000428, -0.001196, -0.000741)),
)  # fmt: skip
#: Joint limits (rad) and torque limits (Nm).
LIMITS = (
    (-2.8973, 2.8973), (-1.7628, 1.7628), (-2.8973, 2.8973), (-3.0718, -0.0698),
    (-2.8973, 2.8973), (-0.0175, 3.7525), (-2.8973, 2.8973),
)  # fmt: skip
TORQUE = (87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0)
#: The hand: turned -45 degrees about the flange's z, its centre point 0.1034 m beyond it.
HAND_YAW = -math.pi / 4
TCP = 0.1034
#: Where the fingers' slide joints are (m above the hand's base) and how wide they open.
FINGER_BASE = 0.0584
FINGER_TRAVEL = 0.04
#: Finger damping (N s/m): a grasp's 20 N closes the fingers at franka_gripper's 0.1 m/s.
FINGER_DAMPING = 100.0
#: A configuration with the hand pointing down, in front of the base.
READY_Q = (0.0, -0.3, 0.0, -2.2, 0.0, 1.9, math.pi / 4)
BOX_MASS = 0.1


def _vec(values: object) -> str:
    return " ".join(f"{float(v):.9g}" for v in values)  # type: ignore[attr-defined]


def _rot_x_quat(alpha: float) -> tuple[float, float, float, float]:
    return (math.cos(alpha / 2), math.sin(alpha / 2), 0.0, 0.0)


def _link(i: int, inner: str) -> str:
    """Body ``link{i+1}``: placed by DH row ``i``, its joint about its own z."""
    a, d, alpha = DH[i]
    pos = (a, -math.sin(alpha) * d, math.cos(alpha) * d)
    mass, com, (ixx, iyy, izz, ixy, ixz, iyz) = INERTIA[i]
    low, high = LIMITS[i]
    # a capsule from this joint towards the next joint's origin, in this link's frame
    na, nd, nalpha = DH[i + 1]
    end = (na, -math.sin(nalpha) * nd, math.cos(nalpha) * nd)
    capsule = ""
    if np.linalg.norm(end) > 1e-6:
        capsule = f'<geom type="capsule" fromto="0 0 0 {_vec(end)}" size="0.05" class="link"/>'
    return (
        f'<body name="link{i + 1}" pos="{_vec(pos)}" quat="{_vec(_rot_x_quat(alpha))}" gravcomp="1">'
        f'<inertial mass="{mass}" pos="{_vec(com)}" fullinertia="{_vec((ixx, iyy, izz, ixy, ixz, iyz))}"/>'
        f'<joint name="joint{i + 1}" range="{low} {high}"/>{capsule}{inner}</body>'
    )


def _hand() -> str:
    a, d, _ = DH[7]
    yaw = (math.cos(HAND_YAW / 2), 0.0, 0.0, math.sin(HAND_YAW / 2))
    fingers = "".join(
        f'<body name="{side}_finger" pos="0 0 {FINGER_BASE}"{quat} gravcomp="1">'
        '<inertial mass="0.015" pos="0 0 0.02" diaginertia="2.4e-6 2.4e-6 7.5e-7"/>'
        f'<joint name="finger_{side}" type="slide" axis="0 1 0" range="0 {FINGER_TRAVEL}" damping="{FINGER_DAMPING}"/>'
        '<geom type="box" size="0.01 0.005 0.027" pos="0 0.005 0.027" class="pad"/></body>'
        for side, quat in (("left", ""), ("right", ' quat="0 0 0 1"'))
    )
    return (
        f'<body name="link8" pos="{a} 0 {d}"><body name="hand" quat="{_vec(yaw)}" gravcomp="1">'
        '<inertial mass="0.73" pos="-0.01 0 0.03" diaginertia="0.001 0.0025 0.0017"/>'
        '<geom type="box" size="0.02 0.1 0.03" pos="0 0 0.03" class="hand"/>'
        f'<site name="tcp" pos="0 0 {TCP}"/>{fingers}</body></body>'
    )


def box_name(name: str) -> str:
    """The MuJoCo body of an object."""
    return f"object_{name}"


def panda_mjcf(objects: dict[str, FloatArray], box: float = 0.05) -> str:
    """The model: the arm at the origin (its base frame is MuJoCo's world), a table under the
    objects, and each object a ``box``-sized cube whose frame is its top centre."""
    inner = _hand()
    for i in reversed(range(7)):
        inner = _link(i, inner)
    lowest = min((float(t[2, 3]) for t in objects.values()), default=box)
    table = lowest - box
    bodies = []
    for name, transform in objects.items():
        p, q = pq_from_transforms(transform[np.newaxis])
        centre = transform[:3, :3] @ np.array([0.0, 0.0, -box / 2]) + p[0]
        wxyz = (q[0][3], q[0][0], q[0][1], q[0][2])
        bodies.append(
            f'<body name="{box_name(name)}" pos="{_vec(centre)}" quat="{_vec(wxyz)}"><freejoint/>'
            f'<geom type="box" size="{box / 2} {box / 2} {box / 2}" mass="{BOX_MASS}" class="object"/></body>'
        )
    motors = "".join(
        f'<motor name="motor{i + 1}" joint="joint{i + 1}" ctrlrange="{-t} {t}"/>'
        for i, t in enumerate(TORQUE)
    )
    fingers = "".join(
        f'<motor name="finger_{side}" joint="finger_{side}" ctrlrange="-70 70"/>'
        for side in ("left", "right")
    )
    return f"""<mujoco model="panda">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast" cone="elliptic" impratio="10"/>
  <default>
    <joint armature="0.1" damping="1" axis="0 0 1"/>
    <default class="link"><geom contype="0" conaffinity="0" rgba="0.9 0.9 0.9 1"/></default>
    <default class="hand"><geom rgba="0.9 0.9 0.9 1" friction="1 0.01 0.001"/></default>
    <default class="pad"><geom rgba="0.2 0.2 0.2 1" friction="1.5 0.01 0.001" solref="0.004 1"/></default>
    <default class="object"><geom rgba="0.8 0.3 0.2 1" friction="1 0.01 0.001" solref="0.004 1"/></default>
  </default>
  <worldbody>
    <light pos="0 0 2" dir="0 0 -1"/>
    <geom name="table" type="box" pos="0.5 0 {table - 0.02}" size="0.6 0.8 0.02" rgba="0.6 0.5 0.4 1"/>
    <body name="link0"><geom type="cylinder" size="0.06 0.07" pos="0 0 0.07" class="link"/><geom type="capsule" fromto="0 0 0.1 0 0 {DH[0][1]}" size="0.05" class="link"/>{inner}</body>
    {"".join(bodies)}
  </worldbody>
  <actuator>{motors}{fingers}</actuator>
</mujoco>
"""


__all__ = ["DH", "INERTIA", "READY_Q", "TCP", "box_name", "panda_mjcf"]
