"""What the simulated robot publishes each control period, as a franka setup behind
``foxglove_bridge`` does: the mocap boxes (``PoseStamped`` in ``world``), the end-effector on
``/tf``, ``/tf_static`` now and then (a latched topic's late subscribers get it soon), the
fingers on ``/joint_states``, and, when one is due, the ``FrankaState``."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..geometry.transforms import FloatArray, pq_from_transforms
from ..sim.conventions import BASE_IN_WORLD, header, pq_fields, transform_fields

FRANKA_TOPIC = "/franka_state_controller/franka_states"
#: Every this many periods, ``/tf_static`` again.
STATIC_EVERY = 20

Message = tuple[str, dict[str, Any]]


def messages(
    t: float, tick: int, ee: FloatArray, objects: dict[str, FloatArray], width: float,
    franka: dict[str, Any] | None,
) -> list[Message]:  # fmt: skip
    """One period's messages at ``t`` (epoch s): the end-effector ``ee`` and the ``objects`` in
    the base frame, the fingers ``width`` apart; ``franka``: a FrankaState's fields besides
    its header and pose (None: none due)."""
    out: list[Message] = []
    # Every pose of this period turned into position and quaternion at once (a call a pose
    # took a fifth of the physical robot's time).
    worlds = [BASE_IN_WORLD @ transform for transform in objects.values()]
    p, q = pq_from_transforms(np.stack([*worlds, ee]))
    for i, name in enumerate(objects):
        fields = {"header": header(t, "world"), "pose": pq_fields(p[i], q[i])}
        out.append((f"/vrpn_mocap/{name}/pose", fields))
    tcp = pq_fields(p[-1], q[-1])
    transform = {"translation": tcp["position"], "rotation": tcp["orientation"]}
    tf = {"header": header(t, "panda_link0"), "child_frame_id": "panda_hand_tcp",
          "transform": transform}  # fmt: skip
    out.append(("/tf", {"transforms": [tf]}))
    if tick % STATIC_EVERY == 0:
        static = transform_fields(t, "world", "panda_link0", BASE_IN_WORLD)
        out.append(("/tf_static", {"transforms": [static]}))
    names = ["panda_finger_joint1", "panda_finger_joint2"]
    fingers = {"position": [width / 2] * 2, "velocity": [0.0] * 2, "effort": [0.0] * 2}
    out.append(("/joint_states", {"header": header(t, ""), "name": names, **fingers}))
    if franka is not None:
        o_t_ee = ee.T.reshape(-1).tolist()
        state = {"header": header(t, ""), "O_T_EE": o_t_ee, "O_T_EE_d": o_t_ee, "robot_mode": 2}
        out.append((FRANKA_TOPIC, state | franka))
    return out


__all__ = ["FRANKA_TOPIC", "Message", "messages"]
