"""Resolving a task in a new scene.

``scene`` reads a scene (JSON or recording) and checks it against the task;
``grouping`` projects candidates into it and groups coinciding goals;
``feedback`` decides what each kind of answer means; ``world`` moves the
scene on (carried frames); ``session`` is the state machine front ends drive.
"""

from .events import Ask, AskRule, Done, Event, Invalid, Resolved
from .grouping import Group, group_goals, project_goals
from .scene import Scene, load_scene
from .session import Session
from .settings import QuerySettings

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
