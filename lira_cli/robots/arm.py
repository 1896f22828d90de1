"""The simulated robot's arm as its server sees it: equilibrium, end-effector, gripper, load,
and what reached it from lira (goals, actions)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..geometry.transforms import FloatArray
from ..sim.motion import OPEN_WIDTH
from ..sim.tasks import HOME


@dataclass
class Arm:
    """The arm's state: the controller's equilibrium, the end-effector, the gripper, what it carries."""

    equilibrium: FloatArray = field(default_factory=HOME.copy)
    ee: FloatArray = field(default_factory=HOME.copy)
    goal: FloatArray | None = None
    width: float = OPEN_WIDTH
    target_width: float = OPEN_WIDTH
    carried: str | None = None
    carried_in_ee: FloatArray = field(default_factory=lambda: np.eye(4))
    force: FloatArray = field(default_factory=lambda: np.zeros(3))
    #: Goals received (a goal published again counts once), and goal messages received.
    goals: int = 0
    #: When (the robot's clock, as the teacher's) each of those goals arrived.
    goal_times: list[float] = field(default_factory=list)
    goal_messages: int = 0
    actions: list[str] = field(default_factory=list)


__all__ = ["Arm"]
