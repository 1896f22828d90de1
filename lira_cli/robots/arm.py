"""The simulated robot's arm as its server sees it: equilibrium, end-effector, gripper, load,
and what reached it from lira (goals, actions)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..geometry.transforms import FloatArray, invert_transforms
from ..sim.motion import OPEN_WIDTH
from ..sim.tasks import BOX, HOME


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
    #: Where the last grasp was commanded (the goal then).
    grasped_at: FloatArray = field(default_factory=lambda: np.full(3, np.nan))

    def act(self, action: str, objects: dict[str, FloatArray]) -> None:
        """An action from lira: ``grasp`` closes on the nearest of ``objects`` (within 4 cm,
        carried from then on; else the fingers close on nothing), ``release`` opens."""
        self.actions.append(action)
        if action == "grasp":
            here = self.ee[:3, 3]
            nearest = min(objects, key=lambda n: float(np.linalg.norm(objects[n][:3, 3] - here)))
            if np.linalg.norm(objects[nearest][:3, 3] - here) < 0.04:
                self.carried = nearest
                self.grasped_at = (self.goal if self.goal is not None else self.ee)[:3, 3].copy()
                self.carried_in_ee = invert_transforms(self.ee[np.newaxis])[0] @ objects[nearest]
                self.target_width = BOX
            else:
                self.target_width = 0.0
        elif action == "release":
            self.carried = None
            self.target_width = OPEN_WIDTH

    def follow(self, step: float) -> bool:
        """The kinematic controller's period: the equilibrium turned to the goal and moved at
        most ``step`` (m) towards it; whether it is there (within 0.1 mm, or no goal)."""
        if self.goal is None:
            return True
        offset = self.goal[:3, 3] - self.equilibrium[:3, 3]
        distance = float(np.linalg.norm(offset))
        self.equilibrium[:3, :3] = self.goal[:3, :3]
        if distance > 1e-12:
            self.equilibrium[:3, 3] += offset * min(1.0, step / distance)
        return bool(np.linalg.norm(self.goal[:3, 3] - self.equilibrium[:3, 3]) < 1e-4)

    def close(self, step: float) -> None:
        """The fingers' period: at most ``step`` (m) towards their target width."""
        self.width += float(np.clip(self.target_width - self.width, -step, step))


__all__ = ["Arm"]
