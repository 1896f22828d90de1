"""A client of the Foxglove WebSocket protocol (``foxglove_bridge``, the Foxglove SDK's server).

Follows the protocol's specification (foxglove/ws-protocol, ``docs/spec.md``):
it offers the subprotocols ``foxglove.sdk.v1`` and ``foxglove.websocket.v1``,
reads ``serverInfo`` and ``advertise``, subscribes to channels by id, takes
binary Message Data frames (opcode 1: subscription id, receive time, payload),
and, where the server has the ``clientPublish`` capability, advertises
channels of its own and sends Client Message Data (opcode 1: channel id,
payload) in an encoding of the server's ``supportedEncodings``. Every
``status`` the server sends is kept for the user (:meth:`FoxgloveClient.check`
hands it on); an error status naming a channel lira advertised (a topic not on
foxglove_bridge's ``client_topic_whitelist``, a type it does not know) is a
refusal, which every wait then reports.

Messages are decoded with the recording room's decoder factories
(:func:`lira_cli.recording.typesys.codec_for`) from the schema the server
advertises, and encoded with the writing room's type registry. A reader
thread takes every frame; a lost connection is kept as a sentence that every
wait reports (:meth:`FoxgloveClient.check`). ``websockets`` is imported here
only, when a client is made.
"""

from __future__ import annotations

import importlib
import json
import re
import struct
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

from ..errors import LiraError, UsageError, optional_module
from ..recording.base import Decoder, DefinitionError, ros_type_name
from ..recording.typesys import SCHEMA_FORMATS, DefinitionFormat, codec_for
from ..writing.typesys import TypeRegistry

#: The subprotocol names offered, the SDK's (foxglove_bridge 3) first, then the original one.
SUBPROTOCOLS = ("foxglove.sdk.v1", "foxglove.websocket.v1")
INSTALL = 'pip install "lira-cli[live]"'
#: A message handler: ``(message type pkg/Name, decoded message, receive time (monotonic s))``.
Handler = Callable[[str, Any, float], None]
#: The protocol's status levels.
LEVELS = {0: "info", 1: "warning", 2: "error"}


@dataclass(frozen=True)
class Status:
    """A status message of the server: ``level`` info, warning or error."""

    level: str
    message: str


def _fix_for(reason: str) -> str:
    """What the user can do about a bridge refusing one of lira's topics."""
    if "whitelist" in reason:
        return "allow the topic in foxglove_bridge's client_topic_whitelist parameter (for example `rosparam set /foxglove_bridge/client_topic_whitelist \"['.*']\"`, then restart the bridge), or publish on an allowed topic with --goal-topic and --action-topic"
    if "type" in reason:
        return "the bridge cannot find the message type: install its package where foxglove_bridge runs"
    return "see the bridge's log for why"


def _refusal(url: str, text: str, ours: dict[str, int]) -> str | None:
    """What a server's error ``text`` says of lira's own channels (``ours``: topic to channel
    id), when it names one."""
    for topic, channel in ours.items():
        named = re.search(rf"(?<![\w/]){re.escape(topic)}(?![\w/])", text)
        if named or re.search(rf"\bchannel {channel}\b", text, re.IGNORECASE):
            return f"{url}: the bridge refused lira's topic {topic}: {text}; {_fix_for(text)}; nothing was sent to the arm on it"
    return None


class LiveError(LiraError):
    """A live connection, topic or robot cannot be used (exit code 1).

    A query stopped by one keeps what was resolved (``keeps_progress``), as a quit does.
    """

    keeps_progress = True


@dataclass(frozen=True)
class ServerChannel:
    """A channel the server advertised."""

    id: int
    topic: str
    encoding: str
    schema_name: str
    schema_encoding: str
    schema: str

    @property
    def msgtype(self) -> str:
        """The message type as ``pkg/Name``."""
        return ros_type_name(self.schema_name) if self.schema_name else ""

    @classmethod
    def advertised(cls, c: dict[str, Any]) -> ServerChannel:
        """A channel of an ``advertise`` message."""
        text = {
            key: str(c.get(key) or "")
            for key in ("encoding", "schemaName", "schemaEncoding", "schema")
        }
        return cls(int(c["id"]), str(c["topic"]), text["encoding"], text["schemaName"],
                   text["schemaEncoding"], text["schema"])  # fmt: skip


def _websockets() -> Any:
    need = "a live scene or robot needs the websockets library"
    return optional_module("websockets.sync.client", need, INSTALL)


def _definition_format(channel: ServerChannel) -> DefinitionFormat:
    encoding = channel.schema_encoding or {"ros1": "ros1msg", "cdr": "ros2msg"}.get(
        channel.encoding, ""
    )
    return SCHEMA_FORMATS.get(encoding, "")


def _connect(url: str, subprotocols: tuple[str, ...], timeout: float) -> Any:
    """The WebSocket connection, open.

    Raises:
        UsageError: Not a WebSocket address.
        LiveError: No server answers there, or it refuses the handshake.
    """
    client = _websockets()
    exceptions = importlib.import_module("websockets.exceptions")
    try:
        connection = client.connect(
            url,
            subprotocols=list(subprotocols),
            open_timeout=timeout,
            max_size=None,
            compression=None,
        )
        # The connection is closed by close(), as a context manager's exit would.
        return connection.__enter__()
    except exceptions.InvalidURI as err:
        msg = f"{url}: not a WebSocket address ({err}); give ws://HOST:PORT"
        raise UsageError(msg) from None
    except exceptions.InvalidStatus as err:
        status = err.response.status_code
        msg = (
            f"{url}: the server refused the WebSocket handshake (HTTP {status}); lira "
            f"offered the subprotocols {', '.join(subprotocols)}: is it a Foxglove WebSocket server?"
        )
        raise LiveError(msg) from None
    except (OSError, TimeoutError, exceptions.WebSocketException) as err:
        reason = "no answer" if isinstance(err, TimeoutError) else str(err) or type(err).__name__
        msg = f"{url}: cannot connect ({reason}); is foxglove_bridge (or lira's simulated robot) running there?"
        raise LiveError(msg) from None


def _publish_encoding(
    url: str, capabilities: list[str], encodings: list[str]
) -> Literal["cdr", "ros1"]:
    """The encoding lira publishes in: the first of the server's that lira writes.

    Raises:
        LiveError: The server takes no published topics, or none in cdr or ros1.
    """
    if "clientPublish" not in capabilities:
        msg = f"{url}: the server does not take published topics (no clientPublish capability); enable client publishing in foxglove_bridge (its capabilities parameter)"
        raise LiveError(msg)
    for encoding in encodings:
        if encoding in ("cdr", "ros1"):
            return encoding  # type: ignore[return-value]
    msg = f"{url}: the server takes published messages only in {', '.join(encodings) or 'no encoding'}; lira publishes cdr (ROS 2) or ros1"
    raise LiveError(msg)


class FoxgloveClient:
    """One connection to a Foxglove WebSocket server.

    Args:
        url: ``ws://HOST:PORT``.
        timeout: Seconds to wait for the connection and the server's first messages.
        subprotocols: The subprotocol names offered.

    Raises:
        LiveError: No server answers there, or it refuses the handshake.
    """

    def __init__(
        self, url: str, timeout: float = 5.0, subprotocols: tuple[str, ...] = SUBPROTOCOLS
    ) -> None:
        self.url = url
        self.timeout = timeout
        self.info: dict[str, Any] = {}
        self.channels: dict[str, ServerChannel] = {}
        self.lost: str | None = None
        self.statuses: list[Status] = []
        #: Why the server refused one of lira's channels, once it has.
        self.refused: str | None = None
        self._unseen: list[Status] = []
        self._on_status: Callable[[Status], None] | None = None
        self._watchers: list[Callable[[], None]] = []
        self._advertised = 0  # advertise messages taken in, for the watchers
        self._watched = 0
        self._lock = threading.Lock()
        self._send_lock = threading.Lock()
        self._handlers: dict[int, tuple[ServerChannel, Handler, Decoder]] = {}
        self._next_subscription = 1
        self._next_channel = 1
        self._published: dict[str, tuple[int, str, TypeRegistry]] = {}
        self._closing = False
        self._ws = _connect(url, subprotocols, timeout)
        self.subprotocol: str = self._ws.subprotocol or ""
        self._thread = threading.Thread(target=self._read, name=f"lira {url}", daemon=True)
        self._thread.start()
        deadline = time.monotonic() + timeout
        while not self.info and time.monotonic() < deadline:
            self.check()
            time.sleep(0.01)
        if not self.info:
            self.close()
            msg = f"{url}: the server sent no serverInfo within {timeout:g} s; is it a Foxglove WebSocket server (foxglove_bridge)?"
            raise LiveError(msg)

    # --- the reader thread ------------------------------------------------------------

    def _read(self) -> None:
        closed = importlib.import_module("websockets.exceptions").ConnectionClosedOK
        try:
            while True:
                frame = self._ws.recv()
                if isinstance(frame, str):
                    self._on_text(frame)
                else:
                    self._on_binary(frame)
        except closed:
            if not self._closing:
                self.lost = f"{self.url}: the server closed the connection"
        except Exception as err:  # noqa: BLE001 - any end of the connection is said as one line
            if not self._closing:
                self.lost = f"{self.url}: the connection was lost ({type(err).__name__}: {err})"

    def _on_text(self, text: str) -> None:
        try:
            message = json.loads(text)
        except ValueError:
            return
        op = message.get("op") if isinstance(message, dict) else None
        if op == "serverInfo":
            self.info = message
        elif op == "advertise":
            with self._lock:
                for c in message.get("channels") or []:
                    channel = ServerChannel.advertised(c)
                    self.channels[channel.topic] = channel
                self._advertised += 1
        elif op == "unadvertise":
            with self._lock:
                gone = set(message.get("channelIds") or [])
                self.channels = {t: c for t, c in self.channels.items() if c.id not in gone}
        elif op == "status":
            self._on_status_message(message)

    def _on_status_message(self, message: dict[str, Any]) -> None:
        level = message.get("level", 0)
        status = Status(LEVELS.get(level, str(level)), str(message.get("message", "")))
        with self._lock:
            self.statuses.append(status)
            self._unseen.append(status)
            if status.level == "error" and self.refused is None:
                ours = {topic: channel for topic, (channel, _, _) in self._published.items()}
                self.refused = _refusal(self.url, status.message, ours)

    def _on_binary(self, frame: bytes) -> None:
        if len(frame) < 13 or frame[0] != 1:
            return
        subscription, _ = struct.unpack_from("<IQ", frame, 1)
        entry = self._handlers.get(subscription)
        if entry is None:
            return
        channel, handler, decode = entry
        try:
            decoded = decode(memoryview(frame)[13:])
        except Exception:  # noqa: BLE001 - a message that does not decode is skipped
            return
        handler(channel.msgtype, decoded, time.monotonic())

    # --- what the query uses ------------------------------------------------------------

    def check(self) -> None:
        """Raise the lost connection or a refused channel; hand on the statuses received
        since (see :meth:`listen`) and let the watchers see newly advertised channels. Every
        wait calls it, in the thread that waits."""
        if self.lost is not None:
            raise LiveError(self.lost)
        with self._lock:
            unseen, self._unseen = self._unseen, []
            advertised, self._watched = self._advertised != self._watched, self._advertised
        for status in unseen:
            if self._on_status is not None:
                self._on_status(status)
        if advertised:
            for watcher in self._watchers:
                watcher()
        if self.refused is not None:
            raise LiveError(self.refused)

    def listen(self, on_status: Callable[[Status], None]) -> None:
        """Hand every status of the server to ``on_status`` (those already received first)."""
        self._on_status = on_status

    def watch(self, on_advertise: Callable[[], None]) -> None:
        """Call ``on_advertise`` (from :meth:`check`) whenever the server advertised channels."""
        self._watchers.append(on_advertise)
        self._watched = -1

    @property
    def server_name(self) -> str:
        """The name the server gives itself (``foxglove_bridge``), or ``a Foxglove server``."""
        return str(self.info.get("name") or "a Foxglove server")

    @property
    def capabilities(self) -> list[str]:
        """The server's capabilities (``clientPublish``, ``time``, ...)."""
        return [str(c) for c in self.info.get("capabilities") or []]

    @property
    def supported_encodings(self) -> list[str]:
        """The encodings the server takes from clients."""
        return [str(e) for e in self.info.get("supportedEncodings") or []]

    def wait_for(self, topics: list[str], timeout: float) -> list[str]:
        """Wait until the server advertises every topic; the topics still missing."""
        deadline = time.monotonic() + timeout
        while True:
            self.check()
            with self._lock:
                missing = [t for t in topics if t not in self.channels]
            if not missing or time.monotonic() >= deadline:
                return missing
            time.sleep(0.02)

    def subscribe(self, topic: str, handler: Handler) -> ServerChannel:
        """Subscribe to an advertised topic; ``handler`` gets every decoded message.

        Raises:
            LiveError: The topic is not advertised, or its schema cannot be decoded.
        """
        with self._lock:
            channel = self.channels.get(topic)
        if channel is None:
            msg = f"{self.url}: the server does not advertise {topic}"
            raise LiveError(msg)
        try:
            codec, _ = codec_for(
                channel.encoding,
                channel.msgtype or None,
                _definition_format(channel),
                channel.schema,
            )
        except DefinitionError as err:
            msg = f"{self.url}: topic {topic} ({channel.schema_name or 'no schema'}, {channel.encoding}) cannot be decoded: {err}"
            raise LiveError(msg) from None
        subscription = self._next_subscription
        self._next_subscription += 1
        self._handlers[subscription] = (channel, handler, codec.decode)
        wanted = [{"id": subscription, "channelId": channel.id}]
        self._send(json.dumps({"op": "subscribe", "subscriptions": wanted}))
        return channel

    def advertise(self, topic: str, msgtype: str, custom: dict[str, str] | None = None) -> None:
        """Advertise a topic of ``msgtype`` (``pkg/Name``) in the server's encoding (once)."""
        if topic in self._published:
            return
        encoding = _publish_encoding(self.url, self.capabilities, self.supported_encodings)
        registry = TypeRegistry(2 if encoding == "cdr" else 1, custom)
        text, _ = registry.definition(msgtype)
        channel = self._next_channel
        self._next_channel += 1
        name = registry.fullname(msgtype) if encoding == "cdr" else ros_type_name(msgtype)
        schema = "ros2msg" if encoding == "cdr" else "ros1msg"
        offer = {"id": channel, "topic": topic, "encoding": encoding, "schemaName": name,
                 "schemaEncoding": schema, "schema": text}  # fmt: skip
        self._send(json.dumps({"op": "advertise", "channels": [offer]}))
        self._published[topic] = (channel, msgtype, registry)

    def publish(self, topic: str, fields: dict[str, Any]) -> None:
        """Publish one message (nested fields) on a topic advertised with :meth:`advertise`."""
        channel, msgtype, registry = self._published[topic]
        payload = registry.serialize(msgtype, fields)
        self._send(struct.pack("<BI", 1, channel) + payload)

    def _send(self, data: str | bytes) -> None:
        if self.lost is not None:
            raise LiveError(self.lost)
        try:
            with self._send_lock:  # the goal stream's thread and the query's both send
                self._ws.send(data)
        except Exception as err:  # noqa: BLE001 - a failed send is a lost connection
            self.lost = self.lost or f"{self.url}: the connection was lost ({err})"
            raise LiveError(self.lost) from None

    def close(self) -> None:
        """Close the connection (unadvertising what was published)."""
        self._closing = True
        try:
            if self._published and self.lost is None:
                ids = [c for c, _, _ in self._published.values()]
                with self._send_lock:
                    self._ws.send(json.dumps({"op": "unadvertise", "channelIds": ids}))
            self._ws.close()
        except Exception:  # noqa: BLE001 - closing what is already gone is fine
            pass
        self._thread.join(timeout=2.0)


__all__ = ["SUBPROTOCOLS", "FoxgloveClient", "Handler", "LiveError", "ServerChannel", "Status"]
