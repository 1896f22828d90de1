"""The task model written by ``lira learn``: a public contract, versioned by ``schema_version``.

Units, quaternions, frames and times follow the README's "Conventions"
(every pose in the task's ``base_frame`` unless a field says otherwise).
Nothing is ever deleted:
a candidate that is ruled out stays in the model with ``status:
"eliminated"`` and the ``reason``.
"""

from __future__ import annotations

import math
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from .. import __version__
from .kinds import Action, AnswerKind, EventKind, Feedback, Reason

SCHEMA_VERSION: Literal[1] = 1

Vector3 = tuple[float, float, float]
Quaternion = tuple[float, float, float, float]


class _Model(BaseModel):
    # NaN and infinity are not JSON, and no pose or threshold can be one.
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


#: No pose lira stores or meets lies farther than this (m) from the base: no robot reaches it,
#: and farther coordinates overflow the arithmetic of grouping (a damaged or hand-made file).
FARTHEST = 10_000.0


#: A pair's x is a proportion of the distance between its frames, at least 0.1 mm apart.
_FARTHEST_PROPORTION = FARTHEST / 1e-4


def _within_reach(pose: Pose, what: str, *, pair: bool = False) -> None:
    x, y, z = (abs(v) for v in pose.position)
    far = max(x, y, z)
    if (max(y, z) if pair else far) > FARTHEST or x > (_FARTHEST_PROPORTION if pair else FARTHEST):
        msg = (
            f"{what} {far:.3g} m from its frame's origin, beyond the {FARTHEST:.0f} m any robot "
            "reaches; learn the task again"
        )
        raise ValueError(msg)


class Pose(_Model):
    """A pose: position (m) and orientation (unit quaternion x y z w)."""

    position: Vector3
    orientation: Quaternion

    @field_validator("orientation")
    @classmethod
    def _not_zero(cls, value: Quaternion) -> Quaternion:
        if math.hypot(*value) < 1e-6:
            msg = "an orientation is a unit quaternion [x, y, z, w], not all zeros"
            raise ValueError(msg)
        return value


class Event(_Model):
    """A gripper event: ``grasp`` when it closes, ``release`` when it opens."""

    time: float = Field(description="Seconds from the start of the demonstration.")
    kind: EventKind


class DemoRoles(_Model):
    """Where each role of a demonstration came from."""

    ee: str = Field(description="End-effector source: a topic, or tf:FRAME.")
    gripper: str = Field(description="Gripper topic.")
    frames: dict[str, str] = Field(
        description="Candidate frame name to its source (topic or tf:FRAME)."
    )


class DemoSegment(_Model):
    """One movement primitive of one demonstration, with what was observed at its end."""

    index: int = Field(ge=1)
    start: float = Field(description="Seconds from the start of the demonstration.")
    end: float = Field(description="Seconds from the start of the demonstration.")
    action_at_end: Action
    gripper_closed: bool
    ee_goal: Pose = Field(
        description="End-effector pose in the base frame at the end of the segment."
    )
    frame_poses: dict[str, Pose] = Field(
        description="Pose of every candidate frame (the base excepted) in the base frame at the end."
    )
    manipulated: list[str] = Field(
        default_factory=list,
        description="Frames that moved rigidly with the closed gripper throughout the segment.",
    )

    @model_validator(mode="after")
    def _reachable(self) -> DemoSegment:
        _within_reach(self.ee_goal, "the end-effector goal lies")
        for name, pose in self.frame_poses.items():
            _within_reach(pose, f"the pose of {name} lies")
        return self


class Demonstration(_Model):
    """A recording used as a demonstration."""

    source: str = Field(description="Path of the recording, as given on the command line.")
    sha256: str
    recorded: str = Field(
        default="",
        description="SHA-256 of the end-effector and gripper samples as recorded, whatever the container: the same demonstration in another container (a rosbags-convert copy) has the same.",
    )
    format: str = Field(description="Container format of the recording.")
    start_time: float = Field(
        description="Start of the demonstration, seconds since the Unix epoch."
    )
    duration: float = Field(ge=0, description="Seconds.")
    roles: DemoRoles
    events: list[Event]
    segments: list[DemoSegment]

    @model_validator(mode="after")
    def _in_order(self) -> Demonstration:
        for position, segment in enumerate(self.segments, start=1):
            if segment.index != position:
                msg = (
                    f"segments[{position - 1}].index is {segment.index}, but it is segment "
                    f"{position} (each index once, from 1)"
                )
                raise ValueError(msg)
        return self


class Candidate(_Model):
    """A hypothesis for a segment's goal: fixed relative to one frame, or to a pair of frames."""

    frames: list[str] = Field(
        min_length=1,
        max_length=2,
        description=(
            "One frame name, or two for a pair frame (origin at the first, x towards the second, "
            "z closest to the base's z)."
        ),
    )
    relative_goal: Pose = Field(
        description=(
            "Mean goal in the candidate's frame. For a pair, position x is a proportion of the "
            "distance between the two frames, y and z are metres."
        )
    )
    variance: float | None = Field(
        ge=0,
        description="Trace of the covariance of the relative goal positions over demonstrations (m²); "
        "null with one demonstration.",
    )
    rotation_spread: float | None = Field(
        ge=0,
        description="RMS geodesic angle (rad) of the relative orientations about their mean; "
        "null with one demonstration.",
    )
    status: Literal["valid", "eliminated"]
    reason: Reason | None = None

    @model_validator(mode="after")
    def _consistent(self) -> Candidate:
        _within_reach(self.relative_goal, "the relative goal lies", pair=len(self.frames) == 2)
        if len(set(self.frames)) != len(self.frames):
            msg = f"a pair needs two different frames, got {self.frames}"
            raise ValueError(msg)
        if self.status == "valid" and self.reason is not None:
            msg = f"a valid candidate has no reason, got {self.reason!r}"
            raise ValueError(msg)
        if self.status == "eliminated" and self.reason is None:
            msg = "an eliminated candidate needs its reason"
            raise ValueError(msg)
        return self


class Prior(_Model):
    """A prior that fired in a segment."""

    name: Literal["manipulated", "manipulation-prior"]
    frames: list[str]
    detail: str


class Segment(_Model):
    """A movement primitive of the task and its goal candidates."""

    index: int = Field(ge=1)
    action_at_end: Action
    gripper_closed: bool = Field(description="The gripper is held closed during the segment.")
    duration: float = Field(ge=0, description="Mean duration over the demonstrations, seconds.")
    priors: list[Prior] = Field(default_factory=list)
    candidates: list[Candidate]

    def valid(self) -> list[Candidate]:
        """The candidates still valid, in model order."""
        return [c for c in self.candidates if c.status == "valid"]


class Parameters(_Model):
    """The thresholds the model was learned with."""

    closed_below: float | None = Field(
        description="Gripper width (m) below which it counts as closed (--closed-below); null when "
        "events are found by width_change or the gripper is a Bool."
    )
    open_above: float | None = Field(
        description="Gripper width (m) above which it counts as open (--open-above); null as closed_below."
    )
    width_change: float | None = Field(
        description="Automatic detection: a closing is a fall of this much (m) below the widest the "
        "gripper has been since the last event, an opening a rise above the narrowest; null with "
        "absolute thresholds or a Bool gripper."
    )
    min_dwell: float = Field(ge=0, description="Seconds a gripper state must last to count.")
    min_displacement: float = Field(
        ge=0, description="A trailing segment moving less (m) is dropped."
    )
    manipulation_distance: float = Field(gt=0, description="m.")
    variance_tolerance: float = Field(ge=0, description="m², above the segment's minimum variance.")
    max_gap: float = Field(
        gt=0, description="Longest stretch without samples bridged by interpolation, s."
    )
    pairs: bool = Field(description="Pair-frame candidates were added (--pairs).")


class Answer(_Model):
    """The teacher's answer to one question."""

    kind: AnswerKind
    direction: Vector3 | None = Field(default=None, description="Push direction in the base frame.")
    position: Vector3 | None = Field(default=None, description="Position moved to, base frame, m.")


class RuleSegment(_Model):
    """One segment a rule covers: the candidate its relation names there, and the goal named."""

    segment: int = Field(ge=1)
    frames: list[str] = Field(
        min_length=1, max_length=2, description="The candidate the relation names in this segment."
    )
    goal: Pose = Field(description="The goal named in the scene the rule was asked in.")


class Rule(_Model):
    """A rule question: one relation that names the goal of several segments at once."""

    id: int = Field(ge=1, description="Number of the rule in this task, from 1.")
    relation: str = Field(
        description="released-on, grasped, last-moved, next-grasped, or frame:NAME (the same "
        "place relative to NAME)."
    )
    description: str = Field(description="What the relation says, as the question said it.")
    segments: list[RuleSegment] = Field(min_length=2)


class HistoryEntry(_Model):
    """One answer of the teacher, as applied to the model."""

    timestamp: str = Field(description="ISO 8601, UTC.")
    scene: str = Field(description="The scene file or recording the question was asked in.")
    segment: int = Field(ge=1)
    feedback: Feedback
    proposed: list[list[str]] = Field(
        description="Candidates of the proposed group, each its frame names."
    )
    answer: Answer
    eliminated: list[list[str]] = Field(description="Candidates this answer eliminated.")
    restored: list[list[str]] = Field(
        default_factory=list,
        description="Candidates this answer made valid again: ruled out by variance alone, "
        "then accepted by the teacher.",
    )
    rule: Rule | None = Field(
        default=None,
        description="The answer was to a rule question (its segment is the rule's first): yes "
        "confirms the rule, a fact of the task; no refuses it. Such an entry eliminates nothing.",
    )
    by_rule: int | None = Field(
        default=None,
        ge=1,
        description="A yes given through the confirmed rule with this id, not asked on its own.",
    )
    sent: Pose | None = Field(
        default=None,
        description="On a robot (--robot --execute): the goal sent to the robot for this "
        "question, in the base frame (the proposed group's goal), at which the answer was given "
        "or felt; null on a file or a live scene alone.",
    )


class PlanSegment(_Model):
    """One resolved (or skipped) segment of a plan."""

    index: int = Field(ge=1)
    action_at_end: Action
    status: Literal["resolved", "unresolved"]
    goal: Pose | None = Field(
        description="End-effector goal in the base frame; null when unresolved."
    )
    frames: list[list[str]] = Field(
        description="The candidates the goal depends on (each its frame names); empty when unresolved."
    )
    asked: bool = Field(description="The teacher was asked about this segment.")


class Progress(_Model):
    """A query that stopped before its last segment: what it resolved, to resume from."""

    scene: str = Field(description="The scene file or recording, as given to lira query.")
    segments: list[PlanSegment] = Field(
        description="The segments handled so far, in order (resolved or skipped)."
    )


class TaskModel(_Model):
    """A task learned by lira."""

    schema_version: Literal[1] = SCHEMA_VERSION
    lira_version: str = __version__
    base_frame: str = Field(description="Frame every pose of the model is expressed in.")
    frames: list[str] = Field(description="Candidate frame names; the base frame first.")
    parameters: Parameters
    demonstrations: list[Demonstration] = Field(min_length=1)
    segments: list[Segment] = Field(min_length=1)
    history: list[HistoryEntry] = Field(default_factory=list)
    progress: list[Progress] = Field(
        default_factory=list,
        description="Queries that stopped early, one per scene: a later query of the same scene "
        "resumes after the segments they handled.",
    )

    @model_validator(mode="after")
    def _consistent(self) -> TaskModel:
        if not self.frames or self.frames[0] != self.base_frame:
            msg = f"frames must start with the base frame {self.base_frame!r}, got {self.frames}"
            raise ValueError(msg)
        if len(set(self.frames)) != len(self.frames):
            msg = f"frames must not repeat a name, got {self.frames}"
            raise ValueError(msg)
        known = set(self.frames)
        for position, segment in enumerate(self.segments, start=1):
            if segment.index != position:
                msg = f"segments[{position - 1}].index is {segment.index}, but it is segment {position}"
                raise ValueError(msg)
            for candidate in segment.candidates:
                unknown = [f for f in candidate.frames if f not in known]
                if unknown:
                    msg = (
                        f"segment {position} has a candidate on {unknown}, which are not in frames"
                    )
                    raise ValueError(msg)
        for demo in self.demonstrations:
            if len(demo.segments) != len(self.segments):
                msg = f"demonstration {demo.source} has {len(demo.segments)} segments, the task {len(self.segments)}"
                raise ValueError(msg)
        for position, entry in enumerate(self.history):
            if entry.segment > len(self.segments):
                msg = f"history[{position}] answers segment {entry.segment}, but the task has {len(self.segments)}"
                raise ValueError(msg)
            if entry.rule is not None and max(r.segment for r in entry.rule.segments) > len(
                self.segments
            ):
                msg = f"history[{position}] holds a rule beyond the task's {len(self.segments)} segments"
                raise ValueError(msg)
        _check_rules(self.history, known)
        for position, stopped in enumerate(self.progress):
            if len(stopped.segments) > len(self.segments):
                msg = f"progress[{position}] holds {len(stopped.segments)} segments, but the task has {len(self.segments)}"
                raise ValueError(msg)
        return self

    def stopped(self, scene: str) -> list[PlanSegment]:
        """The segments a query of ``scene`` that stopped early handled (none: no such query)."""
        entry = next((p for p in self.progress if p.scene == scene), None)
        return list(entry.segments) if entry else []

    def stopping(self, scene: str, done: list[PlanSegment]) -> TaskModel:
        """The task with the query of ``scene`` stopped after ``done`` (none, or every
        segment: the query did not stop early)."""
        progress = [p for p in self.progress if p.scene != scene]
        if done and len(done) < len(self.segments):
            progress.append(Progress(scene=scene, segments=done))
        return self.model_copy(update={"progress": progress})


def _check_rules(history: list[HistoryEntry], known: set[str]) -> None:
    """Rules are numbered once, name distinct segments and known frames, and a yes given
    through a rule names one confirmed before it."""
    confirmed: set[int] = set()
    numbered: set[int] = set()
    for position, entry in enumerate(history):
        rule = entry.rule
        if rule is not None:
            if rule.id in numbered:
                msg = f"history[{position}].rule.id {rule.id} is the number of an earlier rule"
                raise ValueError(msg)
            numbered.add(rule.id)
            segments = [s.segment for s in rule.segments]
            if len(set(segments)) != len(segments):
                msg = f"history[{position}].rule names segment {segments} more than once"
                raise ValueError(msg)
            unknown = sorted({f for s in rule.segments for f in s.frames} - known)
            if unknown:
                msg = f"history[{position}].rule names {unknown}, which are not in frames"
                raise ValueError(msg)
            if entry.answer.kind == "yes":
                confirmed.add(rule.id)
        if entry.by_rule is not None and entry.by_rule not in confirmed:
            msg = f"history[{position}].by_rule is {entry.by_rule}, but no rule of that number was confirmed before it"
            raise ValueError(msg)


class SceneFile(_Model):
    """A new scene for ``lira query``: the pose of every frame in the base frame."""

    base_frame: str = Field(description="Must be the task's base frame.")
    frames: dict[str, Pose] = Field(description="Frame name to its pose in the base frame.")


class Plan(_Model):
    """What a controller would execute in a scene: per segment, a goal and the action at its end."""

    schema_version: Literal[1] = SCHEMA_VERSION
    task: str = Field(description="The task file the plan was made from.")
    scene: str = Field(description="The scene file or recording.")
    base_frame: str
    segments: list[PlanSegment]
