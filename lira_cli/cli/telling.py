"""What the robot says: its events as JSON-lines payloads and as lines for people.

A query's robot events (``goal_sent``, ``push``, ``hold``, ...) are a JSON
line each with ``--protocol jsonl`` and a ``lira: robot: ...`` line on
stderr otherwise; the bridge's own ``connected`` and ``status`` events come
before the front end that shows them exists, so :class:`Told` keeps them
until it does. A status is always also a line on stderr.
"""

from __future__ import annotations

from typing import Any

from ..live.connection import Report, Told
from .render import group_names


def _number(value: float, digits: int = 3) -> str:
    """``value`` to ``digits`` decimals, never ``-0.000``."""
    return f"{round(float(value), digits) + 0.0:.{digits}f}"


def _value(key: str, value: Any) -> str:
    if key == "error":  # metres in the protocol, millimetres for people
        return f"{_number(1000.0 * float(value), 1)} mm"
    if isinstance(value, dict) and "position" in value:
        value = value["position"]
    if isinstance(value, list | tuple) and all(isinstance(v, float | int) for v in value):
        return " ".join(_number(v) for v in value)
    if isinstance(value, list | tuple):  # a group's candidates
        return group_names(value)
    return str(value)


def robot_text(payload: dict[str, Any]) -> str:
    """A robot event for people: ``robot: goal sent: segment 2, goal 0.400 0.000 0.080, ...``;
    ``robot: connected to ws://HOST:PORT (foxglove.websocket.v1, foxglove_bridge)``."""
    if payload["event"] == "connected":
        return f"robot: connected to {payload['url']} ({payload['subprotocol'] or 'no subprotocol'}, {payload['server']})"
    parts = [f"{k} {_value(k, v)}" for k, v in payload.items() if k != "event"]
    return f"robot: {payload['event'].replace('_', ' ')}: " + ", ".join(parts)


__all__ = ["Report", "Told", "robot_text"]
