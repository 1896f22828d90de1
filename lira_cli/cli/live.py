"""The live flags of ``lira query``: ``--scene ws://HOST:PORT`` and ``--robot ws://HOST:PORT``.

The flags become a :class:`~lira_cli.live.connection.LiveRun` (built before
anything is read); :mod:`lira_cli.live.connection` connects to the robot's
Foxglove bridge and reads the scene live; with a robot, the asking front end
is wrapped in :class:`~.robotic.Robotic`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from ..errors import UsageError
from ..live.connection import Connected, LiveRun, scene_of
from ..live.settings import Compliance, FeelSettings, RobotSettings
from .options import check_numbers, given
from .output import note_line

if TYPE_CHECKING:
    from ..demo.roles import RoleSpec
    from ..model import Feedback, TaskModel
    from .querying import FrontEnd

LIVE = "Live (a robot's Foxglove bridge)"


def _option(flag: str, text: str) -> Any:
    return typer.Option(flag, help=text, rich_help_panel=LIVE, show_default=False)


RobotOption = Annotated[
    str | None,
    _option(
        "--robot",
        "Execute each segment on a robot behind foxglove_bridge at ws://HOST:PORT (with --execute), and read the teacher's push or move from the arm.",
    ),
]
ExecuteOption = Annotated[
    bool,
    typer.Option(
        "--execute",
        help="Let lira publish goals and actions to the --robot (nothing is published without it).",
        rich_help_panel=LIVE,
    ),
]
GoalTopicOption = Annotated[
    str | None,
    _option(
        "--goal-topic",
        "Where goals go, as geometry_msgs/PoseStamped in the base frame. \\[default: {goal_topic}]",
    ),
]
ActionTopicOption = Annotated[
    str | None,
    _option(
        "--action-topic",
        "Where actions go, as std_msgs/String grasp or release. \\[default: {action_topic}]",
    ),
]
WaitOption = Annotated[
    float | None,
    _option(
        "--wait",
        "Seconds to wait for the bridge, its topics and every frame's first pose. \\[default: {wait}]",
    ),
]
MotionTimeoutOption = Annotated[
    float | None,
    _option(
        "--motion-timeout", "Seconds a goal may take to be reached. \\[default: {motion_timeout}]"
    ),
]
EventTimeoutOption = Annotated[
    float | None,
    _option(
        "--event-timeout",
        "Seconds an action may take to show in the gripper stream. \\[default: {event_timeout}]",
    ),
]
WorkspaceMarginOption = Annotated[
    float | None,
    _option(
        "--workspace-margin",
        "Refuse goals farther (m) outside the box of the demonstrated goals. \\[default: {workspace_margin}]",
    ),
]
ApproachOption = Annotated[
    float | None,
    _option(
        "--approach",
        "Go to each goal from this far (m) above it, or above the highest frame of the scene in the workspace if that is higher: up, over, then down (a physical arm must not sweep its fingers through the boxes). \\[default: {approach}]",
    ),
]
ComplianceOption = Annotated[
    Compliance | None,
    _option(
        "--compliance",
        "Move feedback: follow (the measured pose sent as the equilibrium) or stiffness (also comply and stiff on the action topic, for a node that zeroes the controller's stiffness). \\[default: {compliance}]",
    ),
]
PushDistanceOption = Annotated[
    float | None,
    _option(
        "--push-distance",
        "A push: the end-effector this far (m) from the commanded path... \\[default: {push_distance}]",
    ),
]
PushForceOption = Annotated[
    float | None,
    _option(
        "--push-force",
        "...or, from a FrankaState, an external force this large (N)... \\[default: {push_force}]",
    ),
]
PushTimeOption = Annotated[
    float | None,
    _option("--push-time", "...for at least this long (s). \\[default: {push_time}]"),
]
ReachToleranceOption = Annotated[
    float | None,
    _option(
        "--reach-tolerance",
        "A goal is reached when the arm rests this close (m) to it. \\[default: {reach_tolerance}]",
    ),
]
MoveRestOption = Annotated[
    float | None,
    _option(
        "--move-rest",
        "A move ends when the arm has rested this long (s) away from the goal. \\[default: {move_rest}]",
    ),
]
AnswerWaitOption = Annotated[
    float | None,
    _option(
        "--answer-wait",
        "Push or move feedback: a goal held this long (s) untouched is a yes. \\[default: {answer_wait}]",
    ),
]


@dataclass(frozen=True)
class LiveFlags:
    """The live flags of a query as given (None: not given, the setting's default)."""

    robot: str | None = None
    execute: bool = False
    goal_topic: str | None = None
    action_topic: str | None = None
    wait: float | None = None
    motion_timeout: float | None = None
    event_timeout: float | None = None
    workspace_margin: float | None = None
    approach: float | None = None
    compliance: Compliance | None = None
    push_distance: float | None = None
    push_force: float | None = None
    push_time: float | None = None
    reach_tolerance: float | None = None
    move_rest: float | None = None
    answer_wait: float | None = None

    def check(self) -> None:
        """Refuse numbers out of range (one line naming the flag)."""
        positive = {
            "--push-distance": self.push_distance, "--push-force": self.push_force,
            "--push-time": self.push_time, "--reach-tolerance": self.reach_tolerance,
            "--move-rest": self.move_rest, "--answer-wait": self.answer_wait,
            "--wait": self.wait, "--motion-timeout": self.motion_timeout,
            "--event-timeout": self.event_timeout, "--workspace-margin": self.workspace_margin,
        }  # fmt: skip
        check_numbers(positive=positive, non_negative={"--approach": self.approach})

    def settings(self) -> RobotSettings:
        """The robot's settings, the feel's among them."""
        from ..live.settings import RobotSettings

        feel = FeelSettings(
            **given(
                push_distance=self.push_distance, push_force=self.push_force,
                push_time=self.push_time, reach_tolerance=self.reach_tolerance,
                move_rest=self.move_rest, answer_wait=self.answer_wait,
            )
        )  # fmt: skip
        robot = RobotSettings(
            **given(
                goal_topic=self.goal_topic, action_topic=self.action_topic, wait=self.wait,
                motion_timeout=self.motion_timeout, event_timeout=self.event_timeout,
                workspace_margin=self.workspace_margin, approach=self.approach,
                compliance=self.compliance,
            )
        )  # fmt: skip
        return replace(robot, feel=feel)


def ws_address(scene: Path | str | None) -> str | None:
    """``ws://HOST:PORT`` when ``scene`` is a WebSocket address (a Path keeps one slash)."""
    if scene is None:
        return None
    text = str(scene)
    for scheme in ("ws:", "wss:"):
        if text.startswith(scheme + "/"):
            return f"{scheme}//{text[len(scheme) :].lstrip('/')}"
    return None


def live_run(scene: Path, flags: LiveFlags) -> LiveRun | None:
    """The live part of a query from its flags; None for a file scene.

    Raises:
        UsageError: A robot without ``--execute``, a robot with a scene file, a bad number.
    """
    address, robot = ws_address(scene), flags.robot
    flags.check()
    if robot is not None and ws_address(robot) is None:
        msg = f"--robot {robot}: give the robot's Foxglove bridge as ws://HOST:PORT"
        raise UsageError(msg)
    if robot is not None and not flags.execute:
        msg = "--robot moves the arm: add --execute to let lira publish goals and actions (nothing is published without it); --scene ws://HOST:PORT alone reads the scene without moving anything"
        raise UsageError(msg)
    if address is None:
        if robot is not None:
            msg = "--robot reads the scene of every segment live: give --scene ws://HOST:PORT (the robot's bridge, or the one serving the frames)"
            raise UsageError(msg)
        return None
    return LiveRun(address, ws_address(robot) if robot else None, flags.settings())


def live_scene(
    live: LiveRun | None, at: float | None, model: TaskModel, spec: RoleSpec
) -> Connected | None:
    """``--scene ws://``: connected (None for a file scene), the bridges' statuses said on
    stderr as they come."""
    return scene_of(live, at, model, spec, note_line)


def robotic(front: FrontEnd, connected: Connected, model: TaskModel, mode: Feedback) -> FrontEnd:
    """With ``--robot``: the front end that executes on the robot; else ``front`` itself."""
    if connected.robot_state is None:
        return front
    from ..live.robot import Robot
    from .robotic import Robotic

    report = Robotic.reporter(front)
    connected.told.attach(report)
    robot = Robot(connected.robot_state, model, connected.settings, report)
    return Robotic(front, connected, robot, mode)


__all__ = [
    "LIVE",
    "Connected",
    "LiveFlags",
    "LiveRun",
    "live_run",
    "live_scene",
    "robotic",
    "ws_address",
]
