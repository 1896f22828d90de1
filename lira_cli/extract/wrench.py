"""External force estimates of robot states: what a push on the arm feels like, in the base frame."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from .fields import get


def _franka_force(msg: Any) -> tuple[float, float, float]:
    # O_F_ext_hat_K: the estimated external wrench on the stiffness frame, in the base (O) frame.
    wrench = get(msg, "O_F_ext_hat_K")
    return float(wrench[0]), float(wrench[1]), float(wrench[2])


#: Robot state type to the external force (N, base frame) one message estimates.
WRENCH_READERS: dict[str, Callable[[Any], tuple[float, float, float]]] = {
    "franka_msgs/FrankaState": _franka_force,
}

__all__ = ["WRENCH_READERS"]
