"""The robot of ``lira query --robot``: send a goal, wait until it is reached, act, feel the teacher.

Goals go out as ``geometry_msgs/PoseStamped`` in the base frame on the goal
topic (the equilibrium pose of a Cartesian impedance controller), published
again at a steady rate until the next one (:mod:`.stream`); actions as
``std_msgs/String`` (``grasp``, ``release``) on the action topic. A goal
counts as reached when the measured end-effector rests within the reach
tolerance of it; an action is done when the gripper event is seen in the live
gripper stream, by the same detection as ``lira learn``. Nothing is
published unless the robot was made with ``execute``; a goal outside the
workspace is never sent. Every step is reported through ``report`` (the
JSON-lines events ``goal_sent``, ``goal_reached``, ``push``, ``moved``,
``action``, ``gripper``, ``hold``).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

from ..demo.events import Thresholds, detect_events
from ..geometry.transforms import FloatArray, pq_from_transforms
from ..model import Answer, Feedback, Pose, TaskModel
from .client import LiveError
from .feel import find_push, let_go_at, path_deviation, resting_at
from .settings import ACTION_TOPIC, GOAL_TOPIC, RobotSettings
from .state import LiveState
from .stream import GoalStream, advertise_topics, pose_fields, workspace

#: How often (s) the robot loop looks at the live state.
TICK = 0.02
#: How long (s) after a gripper event the next segment waits.
SETTLE = 0.3
#: The hand has let go of the arm once a push's signal stayed this long (s) below half its
#: threshold.
LET_GO = 0.3


class Robot:
    """A robot behind a Foxglove WebSocket server.

    Args:
        state: The live state (its client is the robot's connection).
        model: The task (base frame, workspace, gripper thresholds).
        settings: Topics, timeouts, thresholds.
        report: Where the robot's events go (a dict per event).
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
        self.base = model.base_frame
        self.settings = settings
        self.report = report
        self.bounds = workspace(model, settings.workspace_margin)
        p = model.parameters
        self.thresholds = Thresholds(p.closed_below, p.open_above, p.width_change)
        self.min_dwell = p.min_dwell
        self.sent: FloatArray | None = None
        self.start: FloatArray | None = None
        self.sent_at = 0.0
        self.held_since: float | None = None
        self.said_reached = False
        #: Until when the arm was felt: an answer asked again is felt anew, not from the same push.
        self.felt_until = 0.0
        self.force_bias = np.zeros(3)
        #: Move feedback: a hand holds the arm, and the equilibrium follows it.
        self.complying = False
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
        low, high = self.bounds
        if not ((position < low).any() or (position > high).any()):
            return None
        where = " ".join(f"{v:.3f}" for v in position)
        box = f"{' '.join(f'{v:.2f}' for v in low)} to {' '.join(f'{v:.2f}' for v in high)}"
        return f"the goal {where} lies outside the workspace ({box} m, the demonstrated goals with --workspace-margin {self.settings.workspace_margin:g})"

    def send(self, segment: int, goal: Pose) -> None:
        """Publish a goal the candidates predict, once it is inside the workspace.

        Raises:
            LiveError: The goal lies outside the workspace (nothing is sent).
        """
        why = self.outside(goal)
        if why is not None:
            msg = f"segment {segment}: {why}; nothing was sent there: widen it with --workspace-margin M if the arm may go there"
            raise LiveError(msg)
        self._stiffen(segment)
        position = np.array(goal.position, dtype=np.float64)
        self._approach(segment, position, goal.orientation)
        self.start = self.ee()[:3, 3].copy()
        self.goals.set(goal.position, goal.orientation)
        self.sent = position
        self.sent_at = time.monotonic()
        self.held_since = None
        self.complying = False
        self.said_reached = False
        self.report(
            {"event": "goal_sent", "segment": segment, "topic": self.settings.goal_topic,
             "goal": {"position": list(goal.position), "orientation": list(goal.orientation)}}
        )  # fmt: skip

    def _approach(self, segment: int, position: FloatArray, orientation: Any) -> None:
        """With ``approach``: up from where the arm is to the travel height (``approach``
        above the goal, or the arm's own height if higher), over the goal, each reached; the
        goal itself is then sent as any goal. An arm already at the goal (within the push
        distance: a teacher moved it there) is sent straight to it."""
        here = self.ee()[:3, 3]
        if (
            not self.settings.approach
            or np.linalg.norm(here - position) <= self.settings.feel.push_distance
        ):
            return
        travel = max(float(here[2]), float(position[2]) + self.settings.approach)
        waypoints = [np.array([here[0], here[1], travel]), np.array([*position[:2], travel])]
        for waypoint in waypoints:
            if np.linalg.norm(self.ee()[:3, 3] - waypoint) <= self.settings.feel.reach_tolerance:
                continue
            self.sent, self.sent_at = waypoint, time.monotonic()
            self.goals.set(waypoint.tolist(), orientation)
            while not self.reached():
                self.client.check()
                self._timed_out(segment)
                time.sleep(TICK)

    def _recent(self, since: float) -> tuple[FloatArray, FloatArray]:
        times, values = self.state.ee.since(since)
        positions = np.array([v[:3, 3] for v in values], dtype=np.float64).reshape(-1, 3)
        return times, positions

    def reached(self, window: float = 0.3) -> bool:
        """The arm rests within the reach tolerance of the goal sent."""
        assert self.sent is not None
        times, positions = self._recent(time.monotonic() - window - 0.1)
        rest = resting_at(times, positions, window, self.settings.feel.rest_radius)
        tolerance = self.settings.feel.reach_tolerance
        return rest is not None and float(np.linalg.norm(rest - self.sent)) <= tolerance

    def _timed_out(self, segment: int) -> None:
        if time.monotonic() - self.sent_at <= self.settings.motion_timeout:
            return
        msg = f"segment {segment}: the robot did not reach the goal within {self.settings.motion_timeout:g} s (--motion-timeout)"
        assert self.sent is not None
        times, positions = self._recent(time.monotonic() - 1.1)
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
        while not self.reached():
            self.client.check()
            self._timed_out(segment)
            time.sleep(TICK)
        self._say_reached(segment)

    def _say_reached(self, segment: int) -> None:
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

    def _force_now(self) -> FloatArray:
        """The force estimate now (median of 0.3 s), taken when the arm first rests on a goal:
        its bias, the weight of what the arm carries, a box set down on another pressing back,
        is no push."""
        _, values = self.state.force.since(time.monotonic() - LET_GO)
        if not values:
            return np.zeros(3)
        return np.asarray(np.median(np.array(values, dtype=np.float64), axis=0), dtype=np.float64)

    def _push_signal(self, since: float) -> tuple[FloatArray, FloatArray, float, str]:
        feel = self.settings.feel
        if self.state.has_force and self.held_since is not None:
            # A force is felt while the arm holds the goal, against its reading when it came
            # to rest there. On the way, a box set down on another, the table, or the arm's
            # own acceleration press on it just as a hand would: there a push is what takes
            # the arm off its path, which none of those do.
            times, values = self.state.force.since(max(since, self.held_since))
            forces = np.array(values, dtype=np.float64).reshape(-1, 3) - self.force_bias
            return times, forces, feel.push_force, "force"
        assert self.start is not None
        assert self.sent is not None
        times, positions = self._recent(since)
        # Moving, a push takes the arm off its path; holding the goal, off the goal itself.
        held = times >= self.held_since if self.held_since is not None else times < 0
        deviation = np.where(
            held[:, np.newaxis],
            positions - self.sent,
            path_deviation(positions, self.start, self.sent),
        )
        return times, deviation, feel.push_distance, "displacement"

    def feel(self, segment: int, mode: Feedback) -> Answer:
        """The teacher's answer felt in the arm: a push, a move, or the goal held untouched (yes)."""
        try:
            return self._feel(segment, mode)
        finally:
            self.felt_until = time.monotonic()

    def _feel(self, segment: int, mode: Feedback) -> Answer:
        """Watch the arm from the goal sent (or the last answer felt) until it answers."""
        feel = self.settings.feel
        since = max(self.sent_at, self.felt_until)
        reached_at: float | None = None
        while True:
            self.client.check()
            now = time.monotonic()
            if mode == "push":
                times, signal, threshold, kind = self._push_signal(since)
                push = find_push(times, signal, threshold, feel.push_time)
                if push is not None:
                    return self._pushed(segment, push[0], push[1], kind, threshold)
            else:
                self._comply(segment)
                times, positions = self._recent(since)
                rest = resting_at(times, positions, feel.move_rest, feel.rest_radius)
                assert self.sent is not None
                if rest is not None and np.linalg.norm(rest - self.sent) > max(
                    feel.push_distance, 2 * feel.reach_tolerance
                ):
                    self.report(
                        {
                            "event": "moved",
                            "segment": segment,
                            "position": [round(float(v), 4) for v in rest],
                        }
                    )
                    return Answer(
                        kind="move", position=(float(rest[0]), float(rest[1]), float(rest[2]))
                    )
            if self.reached():
                if reached_at is None:
                    self._say_reached(segment)
                    if self.held_since is None:
                        # At rest on the goal, no hand is on the arm: what the force estimate
                        # reads now (a box set down on another pressing back) is no push.
                        self.force_bias = self._force_now()
                reached_at = reached_at or now
                self.held_since = self.held_since or now - 0.3
                if now - reached_at >= feel.answer_wait:
                    return Answer(kind="yes")
            else:
                reached_at = None
                self._timed_out(segment)
            time.sleep(TICK)

    def _stiffness(self, segment: int | None, action: str) -> None:
        """With ``--compliance stiffness``: ``comply`` or ``stiff`` on the action topic."""
        if self.settings.compliance != "stiffness":
            return
        self.client.publish(self.settings.action_topic, {"data": action})
        event = {"event": "action", "segment": segment, "action": action}
        self.report({**event, "topic": self.settings.action_topic})

    def _stiffen(self, segment: int | None) -> None:
        """The arm made compliant for a move gets its stiffness back (before the next goal)."""
        if self.complying:
            self.complying = False
            self._stiffness(segment, "stiff")

    def _comply(self, segment: int) -> None:
        """Move feedback: while a hand holds the arm off the goal, the equilibrium follows the
        arm (the measured pose is sent as the equilibrium), so that its spring does not pull
        against the teacher; the goal asked about stays the one the answer is judged from."""
        assert self.sent is not None
        assert self.start is not None
        latest = self.state.ee.latest()
        if latest is None:
            return
        at = np.asarray(latest, dtype=np.float64)
        here = at[:3, 3]
        # Off the commanded path while on the way, off the goal once there: a hand.
        if self.held_since is None:
            off = path_deviation(here[np.newaxis], self.start, self.sent)[0]
        else:
            off = here - self.sent
        if self.complying or np.linalg.norm(off) > self.settings.feel.push_distance:
            if not self.complying:
                self._stiffness(segment, "comply")
            self.complying = True
            p, q = pq_from_transforms(at[np.newaxis])
            self.goals.set(p[0].tolist(), q[0].tolist())

    def _pushed(
        self, segment: int, taken: float, direction: FloatArray, kind: str, threshold: float
    ) -> Answer:
        self.report(
            {
                "event": "push",
                "segment": segment,
                "direction": [round(float(v), 4) for v in direction],
                "signal": kind,
            }
        )
        # The answer is given when the hand lets go, so that the push is not felt again: the
        # signal's running median, from the push on, has stayed below half the threshold for
        # LET_GO seconds, or the arm has come back to rest at the goal it held (a box pressed
        # on another may leave the force estimate a newton or two off its reference, by
        # friction; a hand still on the arm would keep it off the goal).
        deadline = time.monotonic() + self.settings.motion_timeout
        while time.monotonic() < deadline:
            self.client.check()
            times, signal, _, _ = self._push_signal(taken)
            if let_go_at(times, signal, threshold / 2, LET_GO, taken) is not None or self._back(
                taken
            ):
                break
            time.sleep(TICK)
        d = (float(direction[0]), float(direction[1]), float(direction[2]))
        return Answer(kind="push", direction=d)

    def _back(self, since: float) -> bool:
        """Holding a goal, the arm rests again within half the push distance of it, over the
        last LET_GO seconds since ``since``."""
        if self.held_since is None or self.sent is None:
            return False
        times, positions = self._recent(since)
        rest = resting_at(times, positions, LET_GO, self.settings.feel.rest_radius)
        return rest is not None and bool(
            np.linalg.norm(rest - self.sent) <= self.settings.feel.push_distance / 2
        )

    def hold(self) -> None:
        """Command the arm to stay where it is (after a stop, an error or the end)."""
        latest = self.state.ee.latest()
        if self.client.lost is not None or latest is None:
            return
        p, q = pq_from_transforms(np.asarray(latest)[np.newaxis])
        try:
            self.goals.set(p[0], q[0])
            self._stiffen(None)
        except LiveError:
            return
        self.report(
            {
                "event": "hold",
                "position": [round(float(v), 4) for v in p[0]],
                "topic": self.settings.goal_topic,
            }
        )

    def close(self) -> None:
        """Stop publishing the goal (the last one, a hold, published a moment longer)."""
        self.goals.stop()


__all__ = ["ACTION_TOPIC", "GOAL_TOPIC", "Robot", "RobotSettings", "advertise_topics", "workspace"]
