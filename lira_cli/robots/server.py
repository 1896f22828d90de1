"""A simulated robot's Foxglove SDK server, as ``foxglove_bridge`` serves a robot: its topics
advertised with their ROS definitions (ROS 1 ``ros1msg`` or ROS 2 ``ros2msg``), messages
published by their fields, and what a client publishes (lira's goals and actions) decoded
and handed to the robot."""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any, Literal

from ..recording.typesys import SCHEMA_FORMATS, codec_for
from ..sim.franka_msgs import ERRORS, FRANKA_STATE, ROS1_TYPES
from ..writing.typesys import TypeRegistry


class RobotServer:
    """The server: ``received(message)`` is called (on the server's thread) with each message a
    client publishes, decoded.

    Args:
        ros: 1 (ros1 encoding, ros1msg schemas) or 2 (cdr, ros2msg).
        host, port: Where it listens (port 0: any free one).
        received: What to do with a client's message.
    """

    def __init__(
        self, ros: Literal[1, 2], host: str, port: int, received: Callable[[Any], None]
    ) -> None:
        custom = (
            dict(ROS1_TYPES)
            if ros == 1
            else {"franka_msgs/Errors": ERRORS, "franka_msgs/FrankaState": FRANKA_STATE}
        )
        self.ros = ros
        self.registry = TypeRegistry(ros, custom)
        self.encoding = "ros1" if ros == 1 else "cdr"
        self.received = received
        self._decoders: dict[int, tuple[str, Any]] = {}
        foxglove = importlib.import_module("foxglove")
        websocket = importlib.import_module("foxglove.websocket")
        self.context = foxglove.Context()
        self.server = foxglove.start_server(
            name="lira simulated robot",
            host=host,
            port=port,
            context=self.context,
            capabilities=[websocket.Capability.ClientPublish],
            supported_encodings=[self.encoding],
            server_listener=self,
        )
        self.port = self.server.port
        self.channels: dict[str, tuple[Any, str]] = {}

    def channel(self, topic: str, msgtype: str) -> None:
        """Advertise ``topic`` of ROS type ``msgtype``."""
        foxglove = importlib.import_module("foxglove")
        text, _ = self.registry.definition(msgtype)
        name = self.registry.fullname(msgtype) if self.ros == 2 else msgtype
        schema = foxglove.Schema(
            name=name, encoding="ros2msg" if self.ros == 2 else "ros1msg", data=text.encode()
        )
        channel = foxglove.Channel(
            topic, schema=schema, message_encoding=self.encoding, context=self.context
        )
        self.channels[topic] = (channel, msgtype)

    def publish(self, topic: str, fields: dict[str, Any]) -> None:
        """Publish one message (nested fields) on an advertised topic."""
        channel, msgtype = self.channels[topic]
        channel.log(self.registry.serialize(msgtype, fields))

    def stop(self) -> None:
        """Stop serving (a client sees the connection close)."""
        self.server.stop()

    # --- the ServerListener protocol: what a client publishes --------------------------

    def on_client_advertise(self, client: Any, channel: Any) -> None:
        """Build the decoder of a topic the client advertises."""
        text = (channel.schema or b"").decode()
        fmt = SCHEMA_FORMATS.get(channel.schema_encoding or "", "")
        codec, _ = codec_for(channel.encoding, channel.schema_name, fmt, text)
        self._decoders[channel.id] = (channel.topic, codec.decode)

    def on_subscribe(self, client: Any, channel: Any) -> None:
        """Nothing to do: every topic is published all the time."""

    def on_unsubscribe(self, client: Any, channel: Any) -> None:
        """Nothing to do."""

    def on_client_unadvertise(self, client: Any, client_channel_id: int) -> None:
        """Forget a topic the client no longer publishes."""
        self._decoders.pop(client_channel_id, None)

    def on_message_data(self, client: Any, client_channel_id: int, data: bytes) -> None:
        """A message from the client, on a topic it advertised."""
        entry = self._decoders.get(client_channel_id)
        if entry is not None:
            self.received(entry[1](data))


__all__ = ["RobotServer"]
