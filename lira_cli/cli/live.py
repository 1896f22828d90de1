"""The live flags of ``lira query``: ``--scene ws://HOST:PORT`` and ``--robot ws://HOST:PORT``.

The flags become a :class:`LiveRun` (built before anything is read), which
connects to the robot's Foxglove bridge, reads the scene live and, with a
robot, wraps the asking front end in :class:`~.robotic.Robotic`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from ..errors import LiraError, UsageError
from ..live.settings import Compliance
from .options import check_numbers, given
from .telling import Told

if TYPE_CHECKING:
    from ..demo.roles import RoleSpec
    from ..live.client import FoxgloveClient
    from ..live.settings import RobotSettings
    from ..live.state import LiveState
    from ..model import Feedback, TaskModel
    from ..query import Scene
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
        "Go to each goal from this far (m) above it: up, over, then down (a physical arm must not sweep its fingers through the boxes). \\[default: {approach}]",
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

_FEEL = ("push_distance", "push_force", "push_time", "reach_tolerance", "move_rest", "answer_wait")
_COUNTED = ("wait", "motion_timeout", "event_timeout", "workspace_margin")
_ROBOT = ("goal_topic", "action_topic", *_COUNTED, "approach", "compliance")


def ws_address(scene: Path | str | None) -> str | None:
    """``ws://HOST:PORT`` when ``scene`` is a WebSocket address (a Path keeps one slash)."""
    if scene is None:
        return None
    text = str(scene)
    for scheme in ("ws:", "wss:"):
        if text.startswith(scheme + "/"):
            return f"{scheme}//{text[len(scheme) :].lstrip('/')}"
    return None


@dataclass(frozen=True)
class LiveRun:
    """Where the live scene and the robot are, and how lira treats them."""

    scene: str
    robot: str | None
    settings: RobotSettings


def live_run(scene: Path, flags: dict[str, Any]) -> LiveRun | None:
    """The live part of a query from its flags (``locals()`` of the command); None for a file scene.

    Raises:
        UsageError: A robot without ``--execute``, a robot with a scene file, a bad number.
    """
    from ..live.settings import FeelSettings, RobotSettings

    address, robot = ws_address(scene), flags.get("robot")
    numbers = {f"--{k.replace('_', '-')}": flags.get(k) for k in (*_FEEL, *_COUNTED)}
    check_numbers(positive=numbers, non_negative={"--approach": flags.get("approach")})
    if robot is not None and ws_address(robot) is None:
        msg = f"--robot {robot}: give the robot's Foxglove bridge as ws://HOST:PORT"
        raise UsageError(msg)
    if robot is not None and not flags.get("execute"):
        msg = "--robot moves the arm: add --execute to let lira publish goals and actions (nothing is published without it); --scene ws://HOST:PORT alone reads the scene without moving anything"
        raise UsageError(msg)
    if address is None:
        if robot is not None:
            msg = "--robot reads the scene of every segment live: give --scene ws://HOST:PORT (the robot's bridge, or the one serving the frames)"
            raise UsageError(msg)
        return None
    feel = FeelSettings(**given(**{k: flags.get(k) for k in _FEEL}))
    settings = replace(RobotSettings(**given(**{k: flags.get(k) for k in _ROBOT})), feel=feel)
    return LiveRun(address, ws_address(robot) if robot else None, settings)


@dataclass
class Connected:
    """The live connections of a query: the scene's and, with a robot, the robot's."""

    scene: Scene
    scene_state: LiveState
    robot_state: LiveState | None
    clients: list[FoxgloveClient]
    settings: RobotSettings
    told: Told

    @property
    def on_robot(self) -> bool:
        """A robot executes each segment: the query asks segment by segment, with the arm at
        that segment's goal, and no rule question (a later segment's scene is not there yet)."""
        return self.robot_state is not None

    def close(self) -> None:
        """Close every connection."""
        for client in self.clients:
            client.close()


def connect(live: LiveRun, model: TaskModel, spec: RoleSpec) -> Connected:
    """Connect (advertising the robot's goal and action topics at once), subscribe, and wait
    for every frame's first pose.

    Raises:
        LiveError: No server, a topic that cannot be decoded, frames still missing after
            ``--wait``, a topic of lira's the bridge refuses.
    """
    from ..live.client import FoxgloveClient
    from ..live.state import LiveState, task_roles
    from ..live.stream import advertise_topics

    roles, wait, told = task_roles(model, spec), live.settings.wait, Told()
    clients: list[FoxgloveClient] = []
    try:
        for url in dict.fromkeys([live.scene, live.robot]):
            if url is not None:
                clients.append(FoxgloveClient(url, timeout=wait))
                told.listen_to(clients[-1])
        robot = clients[-1] if live.robot is not None else None
        if robot is not None:
            advertise_topics(robot, live.settings)
        states = [LiveState(c, roles, robot=c is robot) for c in clients]
        for state in states:
            state.subscribe()
        scene = states[0].wait_scene(wait, live.scene)
    except BaseException as err:
        for client in clients:
            client.close()
        if isinstance(err, LiraError):
            err.events = told.waiting
        raise
    robot_state = states[-1] if robot is not None else None
    return Connected(scene, states[0], robot_state, clients, live.settings, told)


def live_scene(
    live: LiveRun | None, at: float | None, model: TaskModel, spec: RoleSpec
) -> Connected | None:
    """``--scene ws://``: connect and read the scene (None for a file scene); without a
    robot, the connection is closed once the scene is read."""
    if live is None:
        return None
    if at is not None:
        msg = "--at applies to a recording, not to a live scene"
        raise UsageError(msg)
    connected = connect(live, model, spec)
    if live.robot is None:
        connected.close()  # its statuses were said on stderr
    return connected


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
    "LiveRun",
    "connect",
    "live_run",
    "live_scene",
    "robotic",
    "ws_address",
]
