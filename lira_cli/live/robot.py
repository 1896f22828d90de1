"""The robot of ``lira query --robot``: send a goal, wait until it is reached, act, feel the teacher.

Goals and actions are :mod:`.motion`'s; here the teacher's answer is felt in the
arm (a push, a move, or the goal held untouched), and the arm is made
compliant for a move and held at the end. Nothing is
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

from ..geometry.transforms import FloatArray, pq_from_transforms
from ..model import Answer, Feedback, Pose, TaskModel
from .client import LiveError
from .feel import find_push, leaning, let_go_at, path_deviation, resting_at
from .motion import REST_WINDOW, TICK, Motion
from .settings import ACTION_TOPIC, GOAL_TOPIC, RobotSettings
from .state import LiveState
from .stream import advertise_topics, workspace

#: The hand has let go of the arm once a push's signal stayed this long (s) below half its
#: threshold.
LET_GO = 0.3

Report = Callable[[dict[str, Any]], None]


class Robot:
    """A robot behind a Foxglove WebSocket server: its goals and actions (:attr:`motion`, made
    of the same arguments) and the teacher felt in its arm."""

    def __init__(
        self, state: LiveState, model: TaskModel, settings: RobotSettings, report: Report
    ) -> None:
        self.motion = Motion(state, model, settings, report)
        self.state, self.client, self.settings, self.report = state, state.client, settings, report
        self.held_since: float | None = None
        #: Until when the arm was felt: an answer asked again is felt anew, not from the same push.
        self.felt_until = 0.0
        self.force_bias = np.zeros(3)
        #: Move feedback: a hand holds the arm, and the equilibrium follows it.
        self.complying = False

    def outside(self, goal: Pose) -> str | None:
        """Why the arm may not go to ``goal`` (outside the workspace), None when it may."""
        return self.motion.outside(goal)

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
        self.motion.go(segment, goal)
        self.held_since = None
        self.complying = False

    def reach(self, segment: int) -> None:
        """Wait until the goal sent is reached.

        Raises:
            LiveError: Not within the motion timeout, or the connection is lost.
        """
        self.motion.reach(segment)

    def act(self, segment: int, action: str) -> None:
        """Publish the segment's action and wait for its gripper event (:meth:`Motion.act`)."""
        self.motion.act(segment, action)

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
        times, positions = self.motion.recent(since)
        return times, self._displacement(times, positions), feel.push_distance, "displacement"

    def _displacement(self, times: FloatArray, positions: FloatArray) -> FloatArray:
        """How far a hand would have taken the arm at each of these samples: off its path
        while moving, off the goal itself once holding it."""
        assert self.motion.start is not None
        assert self.motion.sent is not None
        held = times >= self.held_since if self.held_since is not None else times < 0
        return np.where(
            held[:, np.newaxis],
            positions - self.motion.sent,
            path_deviation(positions, self.motion.start, self.motion.sent),
        )

    def feel(self, segment: int, mode: Feedback) -> Answer:
        """The teacher's answer felt in the arm: a push, a move, or the goal held untouched (yes)."""
        try:
            return self._feel(segment, mode)
        finally:
            self.felt_until = time.monotonic()

    def _feel(self, segment: int, mode: Feedback) -> Answer:
        """Watch the arm from the goal sent (or the last answer felt) until it answers."""
        feel = self.settings.feel
        since = max(self.motion.sent_at, self.felt_until)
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
                times, positions = self.motion.recent(since)
                self._comply(segment, since, times, positions)
                rest = resting_at(times, positions, feel.move_rest, feel.rest_radius)
                assert self.motion.sent is not None
                # Only an arm made compliant has been let go where the teacher put it: a stiff
                # one at rest off the goal is held there against its spring (a hand leaning on
                # a box pressed on a stack, taking it just --push-distance up) or blocked.
                if (
                    self.complying
                    and rest is not None
                    and np.linalg.norm(rest - self.motion.sent)
                    > max(feel.push_distance, 2 * feel.reach_tolerance)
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
            if self.motion.reached():
                if reached_at is None:
                    self.motion.say_reached(segment)
                    if self.held_since is None:
                        # At rest on the goal, no hand is on the arm: what the force estimate
                        # reads now (a box set down on another pressing back) is no push.
                        self.force_bias = self._force_now()
                reached_at = reached_at or now
                self.held_since = self.held_since or now - REST_WINDOW
                if now - reached_at >= feel.answer_wait:
                    return Answer(kind="yes")
            else:
                reached_at = None
                self.motion.timed_out(segment)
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

    def _leaned_on(self, since: float, off: FloatArray) -> bool:
        """Holding the goal, with the arm ``off`` it, a hand leans on the arm
        (:func:`.feel.leaning`): the force estimate ``lean_force`` off its reading at rest
        there for ``push_time``, the arm out of the reach tolerance the way the force leans."""
        if not self.state.has_force or self.held_since is None:
            return False
        # From when the arm was seen at rest on the goal: its settling is in the reference.
        times, values = self.state.force.since(max(since, self.held_since + REST_WINDOW))
        forces = np.array(values, dtype=np.float64).reshape(-1, 3) - self.force_bias
        feel = self.settings.feel
        return leaning(times, forces, off, feel.lean_force, feel.push_time, feel.reach_tolerance)

    def _comply(self, segment: int, since: float, times: FloatArray, positions: FloatArray) -> None:
        """Move feedback: while a hand holds the arm off the goal (or, holding it, leans on it:
        :meth:`_leaned_on`), the equilibrium follows the arm (the measured pose is sent as the
        equilibrium), so that its spring does not pull against the teacher; the goal asked
        about stays the one the answer is judged from."""
        latest = self.state.ee.latest()
        if latest is None:
            return
        at = np.asarray(latest, dtype=np.float64)
        feel = self.settings.feel
        # Off the commanded path while on the way, off the goal once there, for --push-time,
        # as a push by displacement: a hand. The controller's own tracking error (a 10 cm
        # approach taken at speed swings a Panda's hand 1.5 cm off its line for an instant)
        # is not one: made compliant by it, the arm drifted off and that rest was a move.
        if len(times) == 0:
            return
        deviation = self._displacement(times, positions)
        if (
            self.complying
            or find_push(times, deviation, feel.push_distance, feel.push_time) is not None
            or self._leaned_on(since, deviation[-1])
        ):
            if not self.complying:
                self._stiffness(segment, "comply")
            self.complying = True
            p, q = pq_from_transforms(at[np.newaxis])
            self.motion.goals.set(p[0].tolist(), q[0].tolist())

    def _pushed(
        self, segment: int, taken: float, direction: FloatArray, kind: str, threshold: float
    ) -> Answer:
        rounded = [round(float(v), 4) for v in direction]
        self.report({"event": "push", "segment": segment, "direction": rounded, "signal": kind})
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
        if self.held_since is None or self.motion.sent is None:
            return False
        times, positions = self.motion.recent(since)
        rest = resting_at(times, positions, LET_GO, self.settings.feel.rest_radius)
        return rest is not None and bool(
            np.linalg.norm(rest - self.motion.sent) <= self.settings.feel.push_distance / 2
        )

    def hold(self) -> None:
        """Command the arm to stay where it is (after a stop, an error or the end)."""
        latest = self.state.ee.latest()
        if self.client.lost is not None or latest is None:
            return
        p, q = pq_from_transforms(np.asarray(latest)[np.newaxis])
        try:
            self.motion.goals.set(p[0], q[0])
            self._stiffen(None)
        except LiveError:
            return
        position = [round(float(v), 4) for v in p[0]]
        self.report({"event": "hold", "position": position, "topic": self.settings.goal_topic})

    def close(self) -> None:
        """Stop publishing the goal (the last one, a hold, published a moment longer)."""
        self.motion.goals.stop()


__all__ = ["ACTION_TOPIC", "GOAL_TOPIC", "Robot", "RobotSettings", "advertise_topics", "workspace"]
