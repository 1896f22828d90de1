"""How lira waits for a live scene, commands a robot and feels the teacher (the flags of
``lira query --scene ws://... --robot ws://...``); costs nothing to import."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

GOAL_TOPIC = "/cartesian_impedance_example_controller/equilibrium_pose"
ACTION_TOPIC = "/lira/action"
#: How lira makes the arm compliant while a teacher moves it: ``follow`` sends the measured
#: pose as the equilibrium; ``stiffness`` also publishes ``comply`` on the action topic (and
#: ``stiff`` when it sends the next goal), for a node that sets the controller's
#: translational stiffness to zero and back.
Compliance = Literal["follow", "stiffness"]


@dataclass(frozen=True)
class FeelSettings:
    """How a push, a move and a reached goal are told.

    Attributes:
        push_distance: A displacement from the commanded path this large (m) may be a push.
        push_force: An external force this large (N) may be a push.
        push_time: ... when it lasts this long (s).
        rest_radius: The arm is at rest when its positions over a window stay this close (m) to their mean.
        reach_tolerance: A goal is reached when the arm rests this close (m) to it.
        move_rest: A move ends when the arm has rested this long (s) away from the goal.
        answer_wait: With push or move feedback, a goal held this long (s) untouched is a yes.
        lean_force: Move feedback, where the robot publishes a force estimate: holding a
            goal, an external force this large (N) for ``push_time`` is a hand taking hold,
            and the arm is made compliant (a hand leaning on a stiff arm to guide it moves it
            less than ``push_distance``: 4 N at 400 N/m is 1 cm).
    """

    push_distance: float = 0.015
    push_force: float = 5.0
    push_time: float = 0.15
    rest_radius: float = 0.005
    reach_tolerance: float = 0.005
    move_rest: float = 1.0
    answer_wait: float = 2.0
    lean_force: float = 3.0


@dataclass(frozen=True)
class RobotSettings:
    """Where lira commands the robot and how long it waits.

    Attributes:
        goal_topic: Where goals go (``geometry_msgs/PoseStamped`` in the base frame).
        action_topic: Where actions go (``std_msgs/String``: ``grasp``, ``release``).
        wait: Seconds to wait for the server, its topics and every frame's first pose.
        motion_timeout: Seconds a goal may take to be reached.
        event_timeout: Seconds an action may take to show as a gripper event.
        workspace_margin: Goals farther (m) outside the box of the demonstrated goals are refused.
        approach: Go to each goal from this far (m) above it: up from where the arm is, over,
            then down to the goal (0: straight to the goal).
        compliance: How the arm is made compliant while a teacher moves it (:data:`Compliance`).
    """

    goal_topic: str = GOAL_TOPIC
    action_topic: str = ACTION_TOPIC
    wait: float = 10.0
    motion_timeout: float = 30.0
    event_timeout: float = 10.0
    workspace_margin: float = 0.15
    approach: float = 0.0
    compliance: Compliance = "follow"
    feel: FeelSettings = field(default_factory=FeelSettings)
