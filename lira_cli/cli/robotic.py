"""The robot as a front end of a query (``lira query --robot ws://... --execute``).

:class:`Robotic` wraps the front end that asks (text prompt or JSON lines):
a question's goal is sent to the robot; with label feedback the robot moves
there and the inner front end asks; with push or move feedback the answer is
felt in the arm. A resolved goal is executed (reached, then the action at
the segment's end, then the gripper event), and the scene of the next
segment is read again from the live topics. Whatever ends the query, the
robot is told to hold where it is, and the connections are closed.
"""

from __future__ import annotations

from typing import Any

from ..geometry.transforms import FloatArray
from ..live.client import LiveError
from ..live.connection import Connected
from ..live.robot import Robot
from ..model import Answer, Feedback
from ..query import Ask, Event, Resolved, Session
from .answers import Quit
from .jsonl import JsonLines
from .output import note_line
from .querying import FrontEnd, Outcome
from .render import group_names
from .telling import robot_text


class Robotic(FrontEnd):
    """Executes the session's goals on a robot and feels the teacher's corrections.

    Args:
        inner: The front end that asks and shows (the protocol is unchanged).
        connected: The live connections; the robot's state must be among them.
        robot: The robot.
        mode: The feedback mode.
    """

    def __init__(self, inner: FrontEnd, connected: Connected, robot: Robot, mode: Feedback) -> None:
        self.inner = inner
        self.connected = connected
        self.robot = robot
        self.mode = mode
        self.at: tuple[float, ...] | None = None  # the goal the robot was last sent

    @staticmethod
    def reporter(inner: FrontEnd) -> Any:
        """Where the robot's events go: protocol lines with JSON lines, notes otherwise."""
        if isinstance(inner, JsonLines):
            return inner.emit

        def said(payload: dict[str, Any]) -> None:
            if payload["event"] != "status":  # a status is said on stderr already
                note_line(robot_text(payload))

        return said

    def _go(self, segment: int, goal: Any) -> None:
        if self.at != tuple(goal.position):
            self.robot.send(segment, goal)
            self.at = tuple(goal.position)

    def show(self, event: Event, session: Session) -> None:
        """Send a question's goal (label: wait until it is reached); execute a resolved goal.

        A question whose goal the arm may not go to (outside the workspace) is asked
        without moving the arm (label), or passed over for the next group (push, move).
        """
        if isinstance(event, Ask):
            why = self.robot.outside(event.goal)
            if why is None:
                self._go(event.segment, event.goal)
                if self.mode == "label":
                    self.robot.reach(event.segment)
            elif self.mode == "label":
                self.note(
                    f"segment {event.segment}: {why}; the arm stays where it is: answer from the goal shown"
                )
            else:
                self._pass_over(event, why, session)
                return
            self.inner.show(event, session)
            return
        self.inner.show(event, session)
        if isinstance(event, Resolved) and event.goal is not None:
            if event.segment <= session.resumed:
                return  # executed before the query stopped
            self._go(event.segment, event.goal)
            self.robot.reach(event.segment)
            action = session.model.segments[event.segment - 1].action_at_end
            self.robot.act(event.segment, action)

    def _pass_over(self, event: Ask, why: str, session: Session) -> None:
        """Push and move are answered at the goal: one the arm may not go to is passed over."""
        group = group_names(event.group)
        self.robot.report(
            {"event": "passed_over", "segment": event.segment, "group": event.group,
             "reason": f"{why}; the arm may not go there to be corrected"}
        )  # fmt: skip
        following = session.pass_over()
        if following is None:
            msg = f"segment {event.segment}: every goal left for it lies outside the workspace, so the arm cannot be sent to one to be corrected ({group} last: {why}); answer with --feedback label (the arm stays put for such a goal), or widen the workspace with --workspace-margin M"
            raise LiveError(msg)
        self.show(following, session)

    def note(self, text: str) -> None:
        """A robot note for people: on stderr, beside the protocol."""
        note_line(f"robot: {text}")

    def ask(self, session: Session) -> Answer | Quit:
        """Label: the inner front end's answer; push and move: felt in the arm."""
        if self.mode == "label":
            return self.inner.ask(session)
        pending = session.pending
        assert pending is not None
        if not isinstance(self.inner, JsonLines):
            how = (
                "push the arm towards the right goal"
                if self.mode == "push"
                else "move the arm to the right goal and hold it there"
            )
            wait = self.robot.settings.feel.answer_wait
            note_line(f"robot: {how}, or leave it at this goal for {wait:g} s for a yes")
        answer = self.robot.feel(pending.segment, self.mode)
        if answer.kind == "yes":
            self.at = tuple(pending.goal.position)
        return answer

    def observe(self, session: Session) -> dict[str, FloatArray] | None:
        """The frames where they are now, after the segment was executed."""
        return self.connected.scene_state.frames_in_base()

    def finish(self, outcome: Outcome) -> None:
        """Hold the arm where it is, report the end, close the connections."""
        try:
            self.robot.hold()
            self.inner.finish(outcome)
        finally:
            self.robot.close()
            self.connected.close()


__all__ = ["Robotic"]
