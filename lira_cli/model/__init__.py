"""The task, scene and plan models (a public contract), their files and JSON Schemas.

``kinds`` holds the literal types the models share and ``answers`` the
teacher's answers and feedback modes (both cost nothing to import);
``task`` defines the pydantic models; ``convert`` turns model poses into
arrays and back; ``files`` reads, validates and writes them; ``schemas``
generates ``schemas/*.schema.json``.
"""

from typing import TYPE_CHECKING

from ..lazy import lazy_attributes
from .kinds import Action as Action
from .kinds import AnswerKind as AnswerKind
from .kinds import EventKind as EventKind
from .kinds import Feedback as Feedback
from .kinds import Reason as Reason

# The names below are listed once, here: each loads on first use from the first of
# _HOMES that has it, so that commands that do not need pydantic or numpy
# (``lira --help``) start fast.
if TYPE_CHECKING:
    from .convert import pose_from_pq as pose_from_pq
    from .convert import pose_from_transform as pose_from_transform
    from .convert import transforms_from_poses as transforms_from_poses
    from .files import load_model as load_model
    from .files import load_scene_file as load_scene_file
    from .files import save_model as save_model
    from .files import save_plan as save_plan
    from .files import validation_lines as validation_lines
    from .files import write_atomic as write_atomic
    from .task import SCHEMA_VERSION as SCHEMA_VERSION
    from .task import Answer as Answer
    from .task import Candidate as Candidate
    from .task import Demonstration as Demonstration
    from .task import DemoRoles as DemoRoles
    from .task import DemoSegment as DemoSegment
    from .task import Event as Event
    from .task import HistoryEntry as HistoryEntry
    from .task import Parameters as Parameters
    from .task import Plan as Plan
    from .task import PlanSegment as PlanSegment
    from .task import Pose as Pose
    from .task import Prior as Prior
    from .task import Progress as Progress
    from .task import Rule as Rule
    from .task import RuleSegment as RuleSegment
    from .task import SceneFile as SceneFile
    from .task import Segment as Segment
    from .task import TaskModel as TaskModel


#: The modules the names above live in, searched in this order.
_HOMES = ("task", "files", "convert")

__getattr__ = lazy_attributes(__name__, _HOMES)
