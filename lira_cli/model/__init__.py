"""The task, scene and plan models (a public contract), their files and JSON Schemas.

``task`` defines the pydantic models and the literal types they share;
``convert`` turns model poses into arrays and back; ``files`` reads,
validates and writes them; ``schemas`` generates ``schemas/*.schema.json``.
"""

import importlib
from typing import TYPE_CHECKING, Any

from .kinds import Action, AnswerKind, EventKind, Feedback, Reason

if TYPE_CHECKING:
    from .convert import pose_from_pq, pose_from_transform, transforms_from_poses
    from .files import (
        load_model,
        load_scene_file,
        save_model,
        save_plan,
        validation_lines,
        write_atomic,
    )
    from .task import (
        SCHEMA_VERSION,
        Answer,
        Candidate,
        Demonstration,
        DemoRoles,
        DemoSegment,
        Event,
        HistoryEntry,
        Parameters,
        Plan,
        PlanSegment,
        Pose,
        Prior,
        Progress,
        SceneFile,
        Segment,
        TaskModel,
    )

#: Where each name lives: the pydantic models and numpy conversions load on first use,
#: so that commands that do not need them (``lira --help``) start fast.
_HOMES = {
    "SCHEMA_VERSION": "task",
    "Answer": "task",
    "Candidate": "task",
    "DemoRoles": "task",
    "DemoSegment": "task",
    "Demonstration": "task",
    "Event": "task",
    "HistoryEntry": "task",
    "Parameters": "task",
    "Plan": "task",
    "PlanSegment": "task",
    "Pose": "task",
    "Prior": "task",
    "Progress": "task",
    "SceneFile": "task",
    "Segment": "task",
    "TaskModel": "task",
    "load_model": "files",
    "load_scene_file": "files",
    "pose_from_pq": "convert",
    "pose_from_transform": "convert",
    "save_model": "files",
    "save_plan": "files",
    "transforms_from_poses": "convert",
    "validation_lines": "files",
    "write_atomic": "files",
}


def __getattr__(name: str) -> Any:
    home = _HOMES.get(name)
    if home is None:
        msg = f"module {__name__!r} has no attribute {name!r}"
        raise AttributeError(msg)
    return getattr(importlib.import_module(f".{home}", __name__), name)


__all__ = [
    "SCHEMA_VERSION",
    "Action",
    "Answer",
    "AnswerKind",
    "Candidate",
    "DemoRoles",
    "DemoSegment",
    "Demonstration",
    "Event",
    "EventKind",
    "Feedback",
    "HistoryEntry",
    "Parameters",
    "Plan",
    "PlanSegment",
    "Pose",
    "Prior",
    "Progress",
    "Reason",
    "SceneFile",
    "Segment",
    "TaskModel",
    "load_model",
    "load_scene_file",
    "pose_from_pq",
    "pose_from_transform",
    "save_model",
    "save_plan",
    "transforms_from_poses",
    "validation_lines",
    "write_atomic",
]
