"""The arm's goals and the gripper's actions in ``lira query --robot``: each goal sent as the equilibrium pose of a
Cartesian impedance controller (``geometry_msgs/PoseStamped`` in the base frame on the goal
topic, published again at a steady rate until the next one: :mod:`.stream`), reached when the
measured end-effector rests within the reach tolerance of it, timed out with where it rests.
With ``approach``, a goal is reached from above (up, over, down). An action goes out as a
``std_msgs/String`` (``grasp``, ``release``) on the action topic and is done when its gripper
event is seen in the live gripper stream, by the same detection as ``lira learn``. Reports
``goal_sent``, ``goal_reached``, ``action`` and ``gripper``."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

from ..demo.events import Thresholds, detect_events
from ..geometry.transforms import FloatArray
from ..model import Pose, TaskModel
from .client import LiveError
from .feel import resting_at
from .settings import RobotSettings
from .state import LiveState
from .stream import GoalStream, advertise_topics, pose_fields, workspace

#: How often (s) the robot loop looks at the live state.
TICK = 0.02
#: How long (s) after a gripper event the next segment waits.
SETTLE = 0.3
#: The arm is seen at rest on a goal once it has rested there this long (s): it has held
#: the goal since that long before.
REST_WINDOW = 0.3


class Motion:
    """The goals and actions of a robot behind a Foxglove WebSocket server.

    Args:
        state: The live state (its client is the robot's connection).
        model: The task (base frame, workspace, gripper thresholds).
        settings: Topics, timeouts, tolerances.
        report: Where the events go (a dict per event).
    """

    def __init__(
        self,
        state: LiveState,
        model: TaskModel,
        settings: RobotSettings,
        report: Callable[[dict[str, Any]], None],
    ) -> None:
        self.state = state
        self.client = state.client
        self.settings = settings
        self.report = report
        self.base = model.base_frame
        p = model.parameters
        self.thresholds = Thresholds(p.closed_below, p.open_above, p.width_change)
        self.min_dwell = p.min_dwell
        self.bounds = workspace(model, settings.workspace_margin)
        #: The goal sent (or the waypoint on the way to it), where the arm was then, when.
        self.sent: FloatArray | None = None
        self.start: FloatArray | None = None
        self.sent_at = 0.0
        self.said_reached = False
        self._check_roles()
        advertise_topics(self.client, settings)
        self.goals = GoalStream(
            self.client, settings.goal_topic, lambda p, q: pose_fields(p, q, self.base)
        )

    def _check_roles(self) -> None:
        """The robot's own topics must be there (within ``wait``) before anything is published."""
        roles = self.state.roles
        needed = {"end-effector (--ee)": roles.ee.name if roles.ee.kind == "topic" else None,
                  "gripper": roles.gripper or None}  # fmt: skip
        self.client.wait_for([t for t in needed.values() if t], self.settings.wait)
        for role, topic in needed.items():
            if topic is not None and topic not in self.client.channels:
                msg = f"{self.client.url}: the server does not advertise the {role} topic {topic} of the task"
                raise LiveError(msg)

    def ee(self) -> FloatArray:
        """The latest end-effector pose (waits for the first one).

        Raises:
            LiveError: No end-effector pose within ``wait`` seconds.
        """
        deadline = time.monotonic() + self.settings.wait
        while (latest := self.state.ee.latest()) is None:
            self.client.check()
            if time.monotonic() > deadline:
                msg = f"{self.client.url}: no end-effector pose from {self.state.roles.ee} within {self.settings.wait:g} s (the task's ee role; --ee names another, --wait waits longer)"
                raise LiveError(msg)
            time.sleep(TICK)
        return np.asarray(latest, dtype=np.float64)

    def outside(self, goal: Pose) -> str | None:
        """Why the arm may not go to ``goal`` (outside the workspace), None when it may."""
        position = np.array(goal.position, dtype=np.float64)
        if self.inside(position):
            return None
        low, high = self.bounds
        where = " ".join(f"{v:.3f}" for v in position)
        box = f"{' '.join(f'{v:.2f}' for v in low)} to {' '.join(f'{v:.2f}' for v in high)}"
        return f"the goal {where} lies outside the workspace ({box} m, the demonstrated goals with --workspace-margin {self.settings.workspace_margin:g})"

    def inside(self, position: FloatArray) -> bool:
        """``position`` lies within the workspace (its bounds included)."""
        low, high = self.bounds
        return not bool((position < low).any() or (position > high).any())

    def go(self, segment: int, goal: Pose) -> None:
        """Send ``goal`` (by way of the approach, if any)."""
        position = np.array(goal.position, dtype=np.float64)
        self._approach(segment, position, goal.orientation)
        self.start = self.ee()[:3, 3].copy()
        self.goals.set(goal.position, goal.orientation)
        self.sent = position
        self.sent_at = time.monotonic()
        self.said_reached = False
        self.report(
            {"event": "goal_sent", "segment": segment, "topic": self.settings.goal_topic,
             "goal": {"position": list(goal.position), "orientation": list(goal.orientation)}}
        )  # fmt: skip

    def _approach(self, segment: int, position: FloatArray, orientation: Any) -> None:
        """With ``approach``: up from where the arm is to the travel height, over the goal,
        down to ``approach`` above the goal, each reached; the goal itself is then sent as any
        goal. The travel height is ``approach`` above the goal or above the highest frame of
        the scene in the workspace (the top of a stack on the way), whichever is higher, or
        the arm's own height if that is higher still. An arm already at the goal (within the
        push distance: a teacher moved it there) is sent straight to it."""
        here = self.ee()[:3, 3]
        if (
            not self.settings.approach
            or np.linalg.norm(here - position) <= self.settings.feel.push_distance
        ):
            return
        heights = [float(position[2])] + [
            float(p[2, 3]) for p in self.state.frames_in_base().values() if self.inside(p[:3, 3])
        ]
        above = float(position[2]) + self.settings.approach
        travel = max(float(here[2]), max(heights) + self.settings.approach)
        waypoints = [np.array([here[0], here[1], travel]), np.array([*position[:2], travel])]
        if travel - above > self.settings.feel.reach_tolerance:
            # Down to ``approach`` above the goal first: a push is felt on the last leg by
            # how far the arm leaves its path, which a long descent does by itself (an
            # impedance-controlled arm swings 2 cm off a 15 cm one).
            waypoints.append(np.array([*position[:2], above]))
        for waypoint in waypoints:
            if np.linalg.norm(self.ee()[:3, 3] - waypoint) <= self.settings.feel.reach_tolerance:
                continue
            self.sent, self.sent_at = waypoint, time.monotonic()
            self.goals.set(waypoint.tolist(), orientation)
            self._until_reached(segment)

    def recent(self, since: float) -> tuple[FloatArray, FloatArray]:
        times, values = self.state.ee.since(since)
        positions = np.array([v[:3, 3] for v in values], dtype=np.float64).reshape(-1, 3)
        return times, positions

    def reached(self, window: float = REST_WINDOW) -> bool:
        """The arm rests within the reach tolerance of the goal sent."""
        assert self.sent is not None
        times, positions = self.recent(time.monotonic() - window - 0.1)
        rest = resting_at(times, positions, window, self.settings.feel.rest_radius)
        tolerance = self.settings.feel.reach_tolerance
        return rest is not None and float(np.linalg.norm(rest - self.sent)) <= tolerance

    def timed_out(self, segment: int) -> None:
        if time.monotonic() - self.sent_at <= self.settings.motion_timeout:
            return
        msg = f"segment {segment}: the robot did not reach the goal within {self.settings.motion_timeout:g} s (--motion-timeout)"
        assert self.sent is not None
        times, positions = self.recent(time.monotonic() - 1.1)
        rest = resting_at(times, positions, 1.0, self.settings.feel.rest_radius)
        if rest is not None:
            off = 1000 * float(np.linalg.norm(rest - self.sent))
            tolerance = 1000 * self.settings.feel.reach_tolerance
            msg += f": the arm rests {off:.1f} mm from it, outside --reach-tolerance ({tolerance:g} mm); an impedance controller may hold a goal a few millimetres off (friction, its nullspace term): widen --reach-tolerance if that is near enough"
        raise LiveError(msg)

    def reach(self, segment: int) -> None:
        """Wait until the goal sent is reached.

        Raises:
            LiveError: Not within the motion timeout, or the connection is lost.
        """
        self._until_reached(segment)
        self.say_reached(segment)

    def _until_reached(self, segment: int) -> None:
        """Wait until the goal (or waypoint) sent is reached, or raise when it times out."""
        while not self.reached():
            self.client.check()
            self.timed_out(segment)
            time.sleep(TICK)

    def say_reached(self, segment: int) -> None:
        assert self.sent is not None
        if self.said_reached:
            return  # once per goal sent
        self.said_reached = True
        error = float(np.linalg.norm(self.ee()[:3, 3] - self.sent))
        self.report({"event": "goal_reached", "segment": segment, "error": round(error, 6)})

    def act(self, segment: int, action: str) -> None:
        """Publish the segment's action and wait for its gripper event.

        Raises:
            LiveError: No such event within the event timeout.
        """
        if action not in ("grasp", "release"):
            return
        sent = time.monotonic()
        self.client.publish(self.settings.action_topic, {"data": action})
        self.report(
            {
                "event": "action",
                "segment": segment,
                "action": action,
                "topic": self.settings.action_topic,
            }
        )
        while True:
            self.client.check()
            _, events = detect_events(
                self.state.gripper_track(sent - 0.2), self.thresholds, self.min_dwell
            )
            if any(kind == action for _, kind in events):
                self.report({"event": "gripper", "segment": segment, "kind": action})
                time.sleep(SETTLE)  # the fingers close (or open) fully; the scene settles
                return
            if time.monotonic() - sent > self.settings.event_timeout:
                msg = f"segment {segment}: no {action} seen on {self.state.roles.gripper} within {self.settings.event_timeout:g} s of publishing it on {self.settings.action_topic} (--event-timeout)"
                raise LiveError(msg)
            time.sleep(TICK)


__all__ = ["REST_WINDOW", "TICK", "Motion"]
