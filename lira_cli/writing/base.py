"""What every writer shares."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any

#: ``(topic, msgtype, time_ns, fields)``: one message to write, its fields as nested dicts.
Record = tuple[str, str, int, dict[str, Any]]


def write_messages(
    messages: Iterable[tuple[str, str, int, dict[str, Any]]],
    add_connection: Callable[[str, str], Any],
    write: Callable[[Any, int, str, dict[str, Any]], None],
) -> None:
    """Feed ``(topic, msgtype, time_ns, fields)`` to a writer, adding each connection once."""
    connections: dict[tuple[str, str], Any] = {}
    for topic, msgtype, time_ns, fields in messages:
        key = (topic, msgtype)
        if key not in connections:
            connections[key] = add_connection(topic, msgtype)
        write(connections[key], time_ns, msgtype, fields)
