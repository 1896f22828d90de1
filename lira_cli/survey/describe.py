"""What a recording holds and which role lira would give each topic and TF frame."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any

from ..demo.inventory import Inventory, take_inventory
from ..demo.roles import (
    RoleSpec,
    Source,
    resolve_base,
    resolve_ee,
    resolve_frames,
    resolve_gripper,
    robot_frames,
)
from ..errors import LiraError, ProgressCallback, Warn
from ..extract import is_robot_state, kind_of
from ..fingerprint import size_on_disk
from ..parallel import read_each
from ..recording import TopicStats


@dataclass
class TopicRow:
    """One topic of the survey.

    Attributes:
        role: What lira does with it, as text (``frame box_black``, ``not used: ...``).
        use: The same for programs: ``{"role": "frame", "name": "box_black"}``,
            ``{"role": "gripper", "detail": "..."}``, ``{"role": "not used", "reason": "..."}``.
    """

    topic: str
    types: list[str]
    count: int | None
    rate: float | None
    first: float | None
    last: float | None
    connections: int
    role: str
    problem: str | None
    use: dict[str, str] = field(default_factory=dict)
    encodings: list[str] = field(default_factory=list)


@dataclass
class FrameRow:
    """One TF frame of the survey."""

    frame: str
    parent: str | None
    static: bool | None
    samples: int
    role: str


@dataclass
class Survey:
    """A recording described for ``lira topics``."""

    path: Path
    format_name: str
    start: float | None
    end: float | None
    topics: list[TopicRow]
    frames: list[FrameRow]
    roles: dict[str, Any]
    size: int = 0
    container: dict[str, str | int] = field(default_factory=dict)
    #: Messages of every topic, where the container counts them.
    messages: int | None = None
    problems: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    #: How the recording is damaged, None when it read whole (its warning is in ``warnings``).
    damage: str | None = None

    def as_json(self) -> dict[str, Any]:
        """A plain-JSON form, for ``--json``."""
        return {
            "path": str(self.path),
            "format": self.format_name,
            "size": self.size,
            "container": self.container,
            "messages": self.messages,
            "start": self.start,
            "duration": None if self.start is None or self.end is None else self.end - self.start,
            "topics": [vars(t) for t in self.topics],
            "tf_frames": [vars(f) for f in self.frames],
            "roles": self.roles,
            "problems": self.problems,
            "warnings": self.warnings,
            "damage": self.damage,
        }


def survey(path: Path, spec: RoleSpec, progress: ProgressCallback | None = None) -> Survey:
    """Read a recording and say what lira would do with each part.

    A role that cannot be resolved is a problem of the survey, not an error:
    ``lira topics`` is how a user finds out which flag to give.

    Raises:
        UsageError, RecordingError: The path is missing or not a recording.
    """
    inv = take_inventory(path, progress=progress)
    problems: list[str] = []
    roles: dict[str, Any] = {"ee": None, "gripper": None, "base": None, "frames": {}}
    topic_roles: dict[str, str] = {}
    frame_roles: dict[str, str] = {}

    def attempt(what: str, call: Any) -> Any:
        try:
            return call()
        except LiraError as err:
            problems.append(f"{what}: {err.message}")
            return None

    gripper = attempt("gripper", lambda: resolve_gripper(inv, spec))
    if gripper is not None:
        roles["gripper"] = gripper
        series = inv.grippers[gripper]
        detail = (
            "+".join(series.joints)
            if series.joints
            else ("closed flag" if series.binary else "width")
        )
        topic_roles[gripper] = f"gripper ({detail})"
    ee: Source | None = attempt("end-effector", lambda: resolve_ee(inv, spec))
    base = None
    if ee is not None:
        roles["ee"] = str(ee)
        _mark(ee, "end-effector", topic_roles, frame_roles)
        base = attempt("base", lambda: resolve_base(inv, spec, ee))
    if ee is not None and base is not None:
        roles["base"] = base
        frame_roles[base] = "base (a candidate)"
        found = attempt("frames", lambda: resolve_frames(inv, spec, ee, base))
        if found is not None:
            frames, tip, skipped = found
            for name, source in frames.items():
                roles["frames"][name] = str(source)
                _mark(source, f"frame {name}", topic_roles, frame_roles)
            for frame in robot_frames(inv, base, tip):
                frame_roles.setdefault(frame, "robot")
            for name, reason in skipped.items():
                topic = next((t for t in inv.poses if reason.startswith(t)), None)
                if topic is not None:
                    why = reason[len(topic) :].removeprefix(":").strip()
                    topic_roles.setdefault(topic, f"not used: {why}")
                else:
                    frame_roles.setdefault(name, f"not a candidate: {reason}")
            for ancestor in inv.tf.ancestors(base):
                frame_roles.setdefault(ancestor, "above the base")
    return Survey(
        size=size_on_disk(path),
        container={k: _count(v) if k in COUNTED else v for k, v in inv.container.items()},
        messages=_total(inv.topics),
        path=path,
        format_name=inv.format_name,
        start=inv.span[0] if inv.span else None,
        end=inv.span[1] if inv.span else None,
        topics=[_topic_row(inv, stats, topic_roles, roles) for stats in inv.topics],
        frames=[_frame_row(inv, frame, frame_roles) for frame in inv.tf.frames],
        roles=roles,
        problems=problems,
        warnings=inv.reading_warnings() + _unreadable_topics(inv),
        damage=inv.report.damage,
    )


#: Container facts that are counts (numbers in ``--json``, plurals in text).
COUNTED = frozenset({"chunks", "storage files"})


def _count(value: str) -> str | int:
    return int(value) if value.isdigit() else value


def _total(topics: list[TopicStats]) -> int | None:
    counts = [t.count for t in topics]
    return None if not counts or None in counts else sum(c for c in counts if c is not None)


def _unreadable_topics(inv: Inventory) -> list[str]:
    """A warning for each topic whose messages cannot be decoded (a definition that does not
    parse), which reading did not already give: its row says why, stderr says it too."""
    return [
        f"{inv.path}: topic {t.topic} cannot be read: {t.problem}"
        for t in inv.topics
        if t.problem and t.topic not in inv.report.skipped
    ]


def _mark(
    source: Source, role: str, topic_roles: dict[str, str], frame_roles: dict[str, str]
) -> None:
    (frame_roles if source.kind == "tf" else topic_roles)[source.name] = role


def _topic_row(
    inv: Inventory, stats: TopicStats, topic_roles: dict[str, str], roles: dict[str, Any]
) -> TopicRow:
    kind = kind_of(stats)
    problem = stats.problem or inv.report.skipped.get(stats.topic)
    if stats.topic in topic_roles:
        role = topic_roles[stats.topic]
    elif kind == "tf":
        role = "TF"
    elif problem:
        role = "skipped"
    elif kind is not None:
        role = f"not used: {_why_unused(inv, stats, kind, roles)}"
    else:
        role = "not used: lira reads no field of this type"
    return TopicRow(
        topic=stats.topic,
        types=stats.msgtypes,
        count=stats.count,
        rate=stats.rate,
        first=stats.first,
        last=stats.last,
        connections=stats.connections,
        role=role,
        problem=problem,
        use=_use(role, problem),
        encodings=stats.encodings,
    )


def _why_unused(inv: Inventory, stats: TopicStats, kind: str, roles: dict[str, Any]) -> str:
    if kind in ("joints", "width", "bool"):
        if roles["gripper"]:
            return f"the gripper is {roles['gripper']}"
        return "no finger joints, or not named like a gripper"
    if stats.topic not in inv.poses:
        return "no usable sample (every pose NaN, infinite or zero)"
    if any(is_robot_state(t) for t in stats.msgtypes):
        return "a robot state, not the end-effector chosen"
    if roles["ee"] is None or roles["base"] is None:
        return "the end-effector or the base is not found, so no candidate goal can be placed in its frame"
    return "not named with --frame"


def _use(role: str, problem: str | None) -> dict[str, str]:
    """The role as a structured object, for ``--json``."""
    if problem:
        return {"role": "skipped", "reason": problem}
    head, _, rest = role.partition(": ")
    if head == "not used":
        return {"role": "not used", "reason": rest}
    if role.startswith("frame "):
        return {"role": "frame", "name": role.removeprefix("frame ")}
    if role.startswith("gripper"):
        return {"role": "gripper", "detail": role.removeprefix("gripper").strip(" ()")}
    return {"role": role.lower()}


def _frame_row(inv: Inventory, frame: str, frame_roles: dict[str, str]) -> FrameRow:
    edge = inv.tf.edges.get(frame)
    return FrameRow(
        frame=frame,
        parent=edge.parent if edge else None,
        static=edge.track.static if edge else None,
        samples=edge.count if edge else 0,
        role=frame_roles.get(frame, "-"),
    )


def survey_each(paths: list[Path], spec: RoleSpec, workers: int) -> list[Survey]:
    """:func:`survey` of every path, ``workers`` at once (the same surveys as one by one)."""
    return read_each(paths, partial(_survey_one, spec=spec), workers, lambda _: None)


def _survey_one(path: Path, warn: Warn, *, spec: RoleSpec) -> Survey:
    return survey(path, spec)
