"""Resolving a task in a new scene.

``scene`` reads a scene (JSON or recording) and checks it against the task;
``placing`` projects candidates into it and ``grouping`` groups coinciding goals;
``feedback`` decides what each kind of answer means; ``world`` moves the
scene on (carried frames); ``question`` is one segment in question, ``rules`` and
``rulebook`` the questions about several; ``session`` is the state machine front ends drive.
"""

from typing import TYPE_CHECKING

from ..lazy import lazy_attributes

# Each name loads on first use from the first of _HOMES that has it, so that the help of
# ``lira query`` reads ``settings`` without numpy and scipy.
if TYPE_CHECKING:
    from .events import Ask as Ask
    from .events import AskRule as AskRule
    from .events import Done as Done
    from .events import Event as Event
    from .events import Invalid as Invalid
    from .events import Resolved as Resolved
    from .grouping import group_goals as group_goals
    from .groups import Group as Group
    from .placing import project_goals as project_goals
    from .scene import Scene as Scene
    from .scene import load_scene as load_scene
    from .session import Session as Session
    from .settings import QuerySettings as QuerySettings

#: The modules the names above live in, searched in this order.
_HOMES = ("settings", "events", "grouping", "placing", "scene", "session")


__all__ = [
    "Ask",
    "AskRule",
    "Done",
    "Event",
    "Group",
    "Invalid",
    "QuerySettings",
    "Resolved",
    "Scene",
    "Session",
    "group_goals",
    "load_scene",
    "project_goals",
]

__getattr__ = lazy_attributes(__name__, _HOMES, __all__)
