"""The live connections of a query: to the scene's bridge and, with ``--robot``, the robot's.

:func:`connect` opens them (advertising the robot's goal and action topics at once),
subscribes, and waits for every frame's first pose; the bridges' own ``connected`` and
``status`` events come before the front end that shows them exists, so :class:`Told`
keeps them until it does. Costs nothing to import: the client is imported when connecting.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from ..errors import LiraError, UsageError

if TYPE_CHECKING:
    from ..demo.roles import RoleSpec
    from ..model import TaskModel
    from ..query import Scene
    from .client import FoxgloveClient, Status
    from .settings import RobotSettings
    from .state import LiveState

Report = Callable[[dict[str, Any]], None]


@dataclass(frozen=True)
class LiveRun:
    """Where the live scene and the robot are, and how lira treats them."""

    scene: str
    robot: str | None
    settings: RobotSettings


@dataclass
class Told:
    """The robot's events (``connected``, ``status``) from before the front end that shows
    them exists, then handed to it; a status is also a line on stderr, whatever shows it."""

    report: Report | None = None
    waiting: list[dict[str, Any]] = field(default_factory=list)
    #: Where a status is said for people, as it comes (a ``lira: robot: ...`` line).
    note: Callable[[str], None] | None = None

    def __call__(self, payload: dict[str, Any]) -> None:
        if self.report is None:
            self.waiting.append(payload)
        else:
            self.report(payload)

    def attach(self, report: Report) -> None:
        """Show the events so far and from now on with ``report``."""
        self.report = report
        for payload in self.waiting:
            report(payload)
        self.waiting.clear()

    def listen_to(self, client: FoxgloveClient) -> None:
        """Tell that ``client`` connected, and every status its server sends."""

        def status(s: Status) -> None:
            if self.note is not None:
                self.note(f"robot: {client.server_name} ({client.url}) {s.level}: {s.message}")
            self({"event": "status", "url": client.url, "level": s.level, "message": s.message})

        self({"event": "connected", "url": client.url, "subprotocol": client.subprotocol,
              "server": client.server_name})  # fmt: skip
        client.listen(status)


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


def connect(
    live: LiveRun, model: TaskModel, spec: RoleSpec, note: Callable[[str], None] | None = None
) -> Connected:
    """Connect (advertising the robot's goal and action topics at once), subscribe, and wait
    for every frame's first pose.

    Raises:
        LiveError: No server, a topic that cannot be decoded, frames still missing after
            ``--wait``, a topic of lira's the bridge refuses.
    """
    from .client import FoxgloveClient  # noqa: PLC0415 - costs nothing to import
    from .state import LiveState, task_roles  # noqa: PLC0415
    from .stream import advertise_topics  # noqa: PLC0415

    roles, wait, told = task_roles(model, spec), live.settings.wait, Told(note=note)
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


def scene_of(
    live: LiveRun | None,
    at: float | None,
    model: TaskModel,
    spec: RoleSpec,
    note: Callable[[str], None] | None = None,
) -> Connected | None:
    """``--scene ws://``: connect and read the scene (None for a file scene); without a
    robot, the connection is closed once the scene is read."""
    if live is None:
        return None
    if at is not None:
        msg = "--at applies to a recording, not to a live scene"
        raise UsageError(msg)
    connected = connect(live, model, spec, note)
    if live.robot is None:
        connected.close()  # its statuses were said on stderr
    return connected


__all__ = ["Connected", "LiveRun", "Report", "Told", "connect", "scene_of"]
