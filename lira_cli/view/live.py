"""The live view of ``lira query --view``: a Foxglove WebSocket server from the Foxglove SDK.

The scene is published at every question and answer with the builders of
:mod:`.scene`, as in the file. The last state of each topic is kept, and a
viewer that subscribes gets it at once: one that connects while a question
waits sees it. When the query ends the server keeps serving the final state
until every viewer has left, the user presses Ctrl-C, or ``--view-linger``
seconds have passed.

The SDK's server speaks the Foxglove WebSocket protocol under its current
name, ``foxglove.sdk.v1``, and refuses a client that offers only the old name,
``foxglove.websocket.v1`` (HTTP 400): it listens on a free local port, and
:class:`~.relay.Relay` on the user's port lets both names in. The SDK's log
lines (a failed handshake among them) go to the ``warn`` callback, not to the
prompt.
"""

from __future__ import annotations

import importlib
import logging
import re
import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from ..errors import UsageError
from . import scene
from .content import SegmentView
from .foxglove import (
    CANDIDATES,
    GROUPS,
    LOG,
    OBJECTS,
    PROPOSED,
    caption_at,
    proposed_members,
    sdk,
    segment_updates,
    transforms,
)
from .relay import Relay

#: Said when the SDK refuses a client's handshake.
REFUSED = (
    "its WebSocket handshake offered neither the subprotocol foxglove.sdk.v1 nor "
    "foxglove.websocket.v1; connect with Foxglove or Lichtblick (Open connection, Foxglove WebSocket)"
)
_REFUSED = re.compile(r"Dropping client (\S+): handshake failed")


class _Forward(logging.Handler):
    """The SDK's log records, as lira's warnings."""

    def __init__(self, warn: Callable[[str], None]) -> None:
        super().__init__(logging.WARNING)
        self.warn = warn
        self.relay: Relay | None = None

    def emit(self, record: logging.LogRecord) -> None:
        message = record.getMessage()
        refused = _REFUSED.search(message)
        if refused:
            viewer = self.relay.viewer(refused.group(1)) if self.relay else refused.group(1)
            self.warn(f"view: refused the viewer at {viewer}: {REFUSED}")
        else:
            self.warn(f"view: {message}")


class _Listener:
    """Sends a topic's last message to a viewer that subscribes; counts the viewers."""

    def __init__(self, live: LiveView) -> None:
        self.live = live
        self.subscriptions: dict[int, set[int]] = {}
        self.lock = threading.Lock()

    def on_subscribe(self, client: Any, channel: Any) -> None:
        with self.lock:
            self.subscriptions.setdefault(client.id, set()).add(channel.id)
        # The server registers the subscription after this returns: send just after.
        threading.Timer(0.05, self.live.republish, args=(channel.topic,)).start()

    def on_unsubscribe(self, client: Any, channel: Any) -> None:
        with self.lock:
            left = self.subscriptions.get(client.id, set())
            left.discard(channel.id)
            if not left:
                self.subscriptions.pop(client.id, None)

    @property
    def viewers(self) -> int:
        with self.lock:
            return len(self.subscriptions)


class LiveView:
    """A Foxglove WebSocket server that shows a query as it goes (``lira query --view``)."""

    def __init__(self, port: int, base: str, warn: Callable[[str], None]) -> None:
        foxglove = sdk()
        channels_module = importlib.import_module("foxglove.channels")
        self.forward = _Forward(warn)
        sdk_log = logging.getLogger("foxglove")
        sdk_log.addHandler(self.forward)
        sdk_log.propagate = False
        self.context = foxglove.Context()
        self.listener = _Listener(self)
        self.last: dict[str, Any] = {}
        self.lock = threading.Lock()
        try:
            self.server = foxglove.start_server(
                name="lira query", port=0, context=self.context, server_listener=self.listener
            )
        except RuntimeError as err:
            self._release_log()
            why = str(err).removeprefix("FoxgloveError: ")
            msg = f"the Foxglove server cannot start ({why})"
            raise UsageError(msg) from None
        try:
            self.relay = Relay("127.0.0.1", port, self.server.port)
        except OSError as err:
            self.server.stop()
            self._release_log()
            msg = f"--view-port {port}: the Foxglove server cannot start ({err.strerror or err}); choose another port with --view-port"
            raise UsageError(msg) from None
        self.forward.relay = self.relay
        self.base = base
        channel = channels_module
        self.channels: dict[str, Any] = {
            "/tf": channel.FrameTransformsChannel("/tf", context=self.context),
            OBJECTS: channel.SceneUpdateChannel(OBJECTS, context=self.context),
            GROUPS: channel.SceneUpdateChannel(GROUPS, context=self.context),
            CANDIDATES: channel.SceneUpdateChannel(CANDIDATES, context=self.context),
            PROPOSED: channel.PosesInFrameChannel(PROPOSED, context=self.context),
            LOG: channel.LogChannel(LOG, context=self.context),
        }

    @property
    def address(self) -> str:
        """Where Foxglove connects (Open connection, Foxglove WebSocket)."""
        return f"ws://127.0.0.1:{self.relay.port}"

    def _send(self, topic: str, message: Any, now: int, *, keep: bool = True) -> None:
        with self.lock:
            if keep:
                self.last[topic] = message
            self.channels[topic].log(message, log_time=now)

    def republish(self, topic: str) -> None:
        """The last message of ``topic`` again, for a viewer that has just subscribed."""
        with self.lock:
            message = self.last.get(topic)
            if message is not None:
                self.channels[topic].log(message, log_time=time.time_ns())

    def publish(self, segment: SegmentView, radius: float, message: str, now: int) -> None:
        """The scene, the groups and the proposed goal of the question being asked."""
        m = scene.m()
        base = self.base
        points = np.array([pose[:3, 3] for pose in segment.frames.values()])
        said = message
        if segment.asked:
            said += f"\nlira asks: is the goal at {proposed_members(segment)}? (answer at lira's prompt)"
        # No lifetime: live, the viewer's clock follows the messages, and a message sent to a
        # viewer that has just subscribed would expire what the others show.
        updates = segment_updates(
            segment, radius, base, now, (said, caption_at(points)), "proposed goal", None
        )
        self._send("/tf", transforms(segment.frames, base, now), now)
        self._send(OBJECTS, scene.objects(list(segment.frames), base, now), now)
        self._send(GROUPS, updates[GROUPS], now)
        self._send(CANDIDATES, updates[CANDIDATES], now)
        poses = [scene.pose(g.position, g.quaternion) for g in segment.groups if g.proposed]
        self._send(
            PROPOSED, m.PosesInFrame(timestamp=scene.stamp(now), frame_id=base, poses=poses), now
        )
        log = m.Log(timestamp=scene.stamp(now), level=m.LogLevel.Info, message=message, name="lira")
        self._send(LOG, log, now, keep=False)

    def linger(self, seconds: float | None, say: Callable[[str], None]) -> None:
        """Serve the final state while a viewer is connected, or for ``seconds``; Ctrl-C ends it."""
        if seconds == 0 or (seconds is None and self.listener.viewers == 0):
            return
        if seconds is None:
            say(
                f"view: still serving the final state to {self.listener.viewers} viewer(s) at "
                f"{self.address}; close the viewer or press Ctrl-C to end"
            )
        else:
            say(
                f"view: serving the final state at {self.address} for {seconds:g} s; Ctrl-C ends it"
            )
        deadline = None if seconds is None else time.monotonic() + seconds
        try:
            while (time.monotonic() < deadline) if deadline is not None else self.listener.viewers:
                time.sleep(0.1)
        except KeyboardInterrupt:
            return

    def _release_log(self) -> None:
        sdk_log = logging.getLogger("foxglove")
        sdk_log.removeHandler(self.forward)
        sdk_log.propagate = True

    def stop(self) -> None:
        """Stop the server."""
        try:
            self.relay.close()
            self.server.stop()
        finally:
            self._release_log()
