"""Servers the live tests talk to: the Foxglove SDK's own, the simulated robot, and a relay
that speaks only the original subprotocol name (as foxglove_bridge 0.8 does)."""

from __future__ import annotations

import asyncio
import contextlib
import json
import re
import threading
import time
from collections.abc import Callable, Collection, Iterator
from typing import Any

import foxglove
import websockets
from websockets.asyncio.client import connect
from websockets.asyncio.server import ServerConnection, serve

from lira_cli.robots.robot import SimRobot
from lira_cli.sim.tasks import TASKS

#: How long (s) a test waits for something that happens over a socket or in another process
#: (a message received, an arm held): over 20x what it takes on a busy 2-core machine. Tests
#: wait for the thing itself, never for a fixed time.
PATIENCE = 30.0


def eventually(condition: Callable[[], bool], timeout: float = PATIENCE) -> bool:
    """Whether ``condition`` holds within ``timeout`` seconds (checked every 10 ms)."""
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.01)
    return True


def sent_until(send: Callable[[], None], received: Callable[[], bool]) -> bool:
    """``send()`` every 50 ms until ``received()``: a server takes a new subscription in after
    it answers, and drops what is logged before (as a ROS publisher does for a subscriber
    still connecting)."""

    def again() -> bool:
        send()
        return eventually(received, 0.05)

    return eventually(again)


@contextlib.contextmanager
def sim_robot(scene: str = "scenario_2", **options: Any) -> Iterator[SimRobot]:
    """The simulated robot with the stacking sample's scene ``scene``, stopped afterwards."""
    robot = SimRobot(TASKS["stacking"].scenes[scene], **options)
    try:
        yield robot
    finally:
        robot.stop()


@contextlib.contextmanager
def sdk_server(**options: Any) -> Iterator[tuple[Any, Any]]:
    """The Foxglove SDK's WebSocket server on a free port, with its own context."""
    context = foxglove.Context()
    server = foxglove.start_server(port=0, context=context, **options)
    try:
        yield server, context
    finally:
        server.stop()


def _filtered(frame: Any, keep: Callable[[dict[str, Any]], bool]) -> Any:
    """An ``advertise`` frame with only the channels ``keep`` keeps (None: none left)."""
    if not isinstance(frame, str) or '"advertise"' not in frame:
        return frame
    message = json.loads(frame)
    if message.get("op") != "advertise":
        return frame
    message["channels"] = [c for c in message["channels"] if keep(c)]
    return json.dumps(message) if message["channels"] else None


@contextlib.contextmanager
def old_bridge(
    target: str, *, whitelist: str | None = None, hide: Collection[str] = ()
) -> Iterator[str]:
    """A relay on a free port that accepts only ``foxglove.websocket.v1`` and passes every
    frame to and from ``target`` (which speaks ``foxglove.sdk.v1``, the same protocol).

    ``whitelist``: as foxglove_bridge's ``client_topic_whitelist``, a client's advertisement
    of a topic it does not match is refused with the bridge's own status message.
    ``hide``: topics of the server never advertised to the client."""
    loop = asyncio.new_event_loop()
    ready = threading.Event()
    address: list[str] = []
    stop = asyncio.Event()

    async def relay(client: ServerConnection) -> None:
        async with connect(target, subprotocols=["foxglove.sdk.v1"]) as upstream:  # type: ignore[list-item]

            async def pump(a: Any, b: Any, keep: Callable[[dict[str, Any]], bool]) -> None:
                with contextlib.suppress(websockets.ConnectionClosed):
                    async for frame in a:
                        passed = _filtered(frame, keep)
                        if passed is not None:
                            await b.send(passed)

            async def refuse(channel: dict[str, Any]) -> None:
                text = f"Can't advertise channel {channel['id']}, topic '{channel['topic']}' not whitelisted"
                await client.send(json.dumps({"op": "status", "level": 2, "message": text}))

            def allowed(channel: dict[str, Any]) -> bool:
                if whitelist is None or re.fullmatch(whitelist, channel["topic"]):
                    return True
                asyncio.get_running_loop().create_task(refuse(channel))
                return False

            await asyncio.wait(
                [
                    asyncio.create_task(pump(client, upstream, allowed)),
                    asyncio.create_task(pump(upstream, client, lambda c: c["topic"] not in hide)),
                ],
                return_when=asyncio.FIRST_COMPLETED,
            )

    async def main() -> None:
        async with serve(relay, "127.0.0.1", 0, subprotocols=["foxglove.websocket.v1"]) as server:  # type: ignore[list-item]
            port = next(iter(server.sockets)).getsockname()[1]
            address.append(f"ws://127.0.0.1:{port}")
            ready.set()
            await stop.wait()

    thread = threading.Thread(target=loop.run_until_complete, args=(main(),), daemon=True)
    thread.start()
    ready.wait(5.0)
    try:
        yield address[0]
    finally:
        loop.call_soon_threadsafe(stop.set)
        thread.join(5.0)
