"""A Foxglove WebSocket client's view of a server's protobuf channels, as the tests read them."""

from __future__ import annotations

import base64
import json
import struct
from typing import Any

from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from google.protobuf.json_format import MessageToDict


def message_class(name: str, descriptor_set: bytes) -> Any:
    """The protobuf class of ``name`` from a serialised FileDescriptorSet (as Foxglove sends it)."""
    files = descriptor_pb2.FileDescriptorSet.FromString(descriptor_set)
    pool = descriptor_pool.DescriptorPool()
    for file in files.file:
        pool.Add(file)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(name))


def subscribe(ws: Any, channels: dict[str, Any], topic: str, subscription: int) -> Any:
    """Subscribe to ``topic`` once it is advertised (``channels``: those seen); its class."""
    while topic not in channels:
        message = ws.recv(timeout=10)
        if isinstance(message, str) and json.loads(message)["op"] == "advertise":
            channels.update({c["topic"]: c for c in json.loads(message)["channels"]})
    channel = channels[topic]
    assert channel["encoding"] == "protobuf"
    ws.send(
        json.dumps(
            {"op": "subscribe", "subscriptions": [{"id": subscription, "channelId": channel["id"]}]}
        )
    )
    return message_class(channel["schemaName"], base64.b64decode(channel["schema"]))


def next_message(ws: Any, cls: Any, subscription: int) -> dict[str, Any]:
    """The next message of ``subscription``, within 5 s."""
    while True:
        frame = ws.recv(timeout=5)
        if isinstance(frame, bytes) and frame[0] == 1:
            (got,) = struct.unpack_from("<I", frame, 1)
            if got == subscription:
                return dict(MessageToDict(cls.FromString(frame[13:])))
