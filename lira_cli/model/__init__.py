"""The task, scene and plan models (a public contract), their files and JSON Schemas.

``task`` defines the pydantic models and the literal types they share;
``convert`` turns model poses into arrays and back; ``files`` reads,
validates and writes them; ``schemas`` generates ``schemas/*.schema.json``.
"""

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
    Action,
    Answer,
    AnswerKind,
    Candidate,
    Demonstration,
    DemoRoles,
    DemoSegment,
    Event,
    EventKind,
    Feedback,
    HistoryEntry,
    Parameters,
    Plan,
    PlanSegment,
    Pose,
    Prior,
    Progress,
    Reason,
    SceneFile,
    Segment,
    TaskModel,
)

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
