"""Which topic or TF frame plays which role: end-effector, gripper, base, candidate frames.

Each role has a flag and an automatic default. When the default is ambiguous
or finds nothing, a :class:`RoleError` lists what was found and the flag to
use.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal, TypeVar

from ..errors import RoleError
from ..extract import GRIPPER_TYPES_TEXT, is_robot_state, kind_of
from .inventory import Inventory

T = TypeVar("T")

#: End-effector TF frames, most specific class first.
EE_FRAME_CLASSES = (
    re.compile(r"tcp", re.IGNORECASE),
    re.compile(r"(^|_)EE$|(^|_)ee(_link)?$"),
    re.compile(r"(^|_)hand$", re.IGNORECASE),
    re.compile(r"^(tool0|flange|eef|end_effector)(_link)?$|end_effector|(^|_)eef$", re.IGNORECASE),
)
_NOT_EE = re.compile(r"finger|camera|optical", re.IGNORECASE)
#: Pose topics that name an end-effector.
EE_TOPIC_HINT = re.compile(
    r"(^|[/_])(ee|eef|tcp|end_?effector|tool)(_pose)?([/_]|$)|current_pose|cartesian_pose|ee_pose",
    re.IGNORECASE,
)
#: Frames the robot is commanded in, searched from the root of the tree down.
BASE_FRAME = re.compile(r"(_link0|^base_link|^base|_base_link|_base)$")
_ROBOT_LINK0 = re.compile(r"_link0$")
#: Trailing topic components that say "pose" rather than naming the object.
_POSE_SUFFIXES = frozenset(
    {"pose", "pose_stamped", "posestamped", "odom", "transform", "tf", "pose_in_frame"}
)


@dataclass(frozen=True)
class Source:
    """Where the samples of a role come from: a topic or a TF frame."""

    kind: Literal["topic", "tf"]
    name: str

    def __str__(self) -> str:
        return f"tf:{self.name}" if self.kind == "tf" else self.name

    @classmethod
    def parse(cls, text: str) -> Source:
        """``tf:FRAME`` or a topic name."""
        text = text.strip()
        if text.startswith("tf:"):
            return cls("tf", text[3:].lstrip("/"))
        return cls("topic", text)


@dataclass
class RoleSpec:
    """The role flags as given (None or empty: find automatically)."""

    ee: str | None = None
    gripper: str | None = None
    frames: list[str] = field(default_factory=list)
    base: str | None = None

    @property
    def explicit(self) -> bool:
        """True when every role is named, so only those topics need decoding."""
        return bool(self.ee and self.gripper and self.frames)


@dataclass
class Roles:
    """The resolved roles of one recording.

    Attributes:
        ee: End-effector source.
        gripper: Gripper topic.
        base: Frame every pose is expressed in.
        frames: Candidate frames by name (the base is a candidate too, implicitly).
        robot_tip: TF frame standing for the robot's end-effector, if any.
        skipped: Frames found automatically but not usable, with the reason.
    """

    ee: Source
    gripper: str
    base: str
    frames: dict[str, Source]
    robot_tip: str | None = None
    skipped: dict[str, str] = field(default_factory=dict)


def _listing(items: list[str], limit: int = 8) -> str:
    if not items:
        return "none"
    shown = ", ".join(items[:limit])
    return shown + (f" and {len(items) - limit} more" if len(items) > limit else "")


def frame_name_for_topic(topic: str, child_frame_id: str = "") -> str:
    """Candidate name of a pose topic: ``/vrpn_client_node/box1/pose`` gives ``box1``."""
    if child_frame_id:
        return child_frame_id.lstrip("/")
    parts = [p for p in topic.strip("/").split("/") if p]
    while len(parts) > 1 and parts[-1].lower() in _POSE_SUFFIXES:
        parts.pop()
    return parts[-1] if parts else topic


def resolve_gripper(inv: Inventory, spec: RoleSpec) -> str:
    """The gripper topic (flag, else the one JointState topic with finger joints, else a named scalar)."""
    if spec.gripper:
        topic = inv.find_topic(spec.gripper)
        if topic is None:
            msg = f"{inv.path}: `gripper` {spec.gripper}: no such topic; topics here: {_listing([t.topic for t in inv.topics])}"
            raise RoleError(msg)
        if topic not in inv.grippers:
            kind = kind_of(next(t for t in inv.topics if t.topic == topic))
            why = (
                "its joint states name no finger joint"
                if kind == "joints"
                else f"it is {inv.msgtype(topic)}, not {GRIPPER_TYPES_TEXT}"
            )
            msg = f"{inv.path}: `gripper` {spec.gripper}: {why}"
            raise RoleError(msg)
        return topic
    joints = sorted(t for t, g in inv.grippers.items() if g.joints)
    if len(joints) > 1:
        named = [t for t in joints if re.search(r"gripper|hand", t, re.IGNORECASE)]
        if len(named) == 1:
            return named[0]
        msg = (
            f"{inv.path}: several JointState topics carry finger joints ({_listing(joints)}); "
            "choose one with `gripper` TOPIC"
        )
        raise RoleError(msg)
    if joints:
        return joints[0]
    scalars = sorted(t for t, g in inv.grippers.items() if not g.joints)
    if len(scalars) == 1:
        return scalars[0]
    if scalars:
        msg = f"{inv.path}: several topics could be the gripper ({_listing(scalars)}); choose one with `gripper` TOPIC"
        raise RoleError(msg)
    msg = (
        f"{inv.path}: no gripper found: no sensor_msgs/JointState topic with finger joints and no "
        "std_msgs Float32/Float64/Bool topic named like a gripper; name it with `gripper` TOPIC"
    )
    raise RoleError(msg)


def ee_frame_candidates(inv: Inventory) -> list[str]:
    """TF frames that look like an end-effector, from the most specific class found."""
    frames = [f for f in inv.tf.frames if not _NOT_EE.search(f)]
    for pattern in EE_FRAME_CLASSES:
        found = [f for f in frames if pattern.search(f)]
        if found:
            # Within a class, keep the deepest frame of each chain (panda_hand_tcp below panda_hand).
            return [
                f for f in found if not any(inv.tf.is_descendant(g, f) for g in found if g != f)
            ]
    return []


def resolve_ee(inv: Inventory, spec: RoleSpec) -> Source:
    """The end-effector source (flag, else a robot-state topic, an EE-named pose topic, a TF frame)."""
    if spec.ee:
        source = Source.parse(spec.ee)
        if source.kind == "tf":
            if source.name not in inv.tf:
                msg = f"{inv.path}: `ee` {spec.ee}: no TF frame {source.name!r}; frames here: {_listing(inv.tf.frames)}"
                raise RoleError(msg)
            return source
        topic = inv.find_topic(source.name)
        if topic is None or topic not in inv.poses:
            poses = sorted(inv.poses)
            why = "no such topic" if topic is None else f"it is {inv.msgtype(topic)}, not a pose"
            msg = f"{inv.path}: `ee` {spec.ee}: {why}; pose topics here: {_listing(poses)}; or use tf:FRAME"
            raise RoleError(msg)
        return Source("topic", topic)
    robot_states = sorted(t for t, p in inv.poses.items() if is_robot_state(p.msgtype))
    if len(robot_states) == 1:
        return Source("topic", robot_states[0])
    if robot_states:
        msg = f"{inv.path}: several robot state topics ({_listing(robot_states)}); choose one with `ee` TOPIC"
        raise RoleError(msg)
    named = sorted(t for t in inv.poses if EE_TOPIC_HINT.search(t))
    if len(named) == 1:
        return Source("topic", named[0])
    frames = ee_frame_candidates(inv)
    if len(frames) == 1 and not named:
        return Source("tf", frames[0])
    found = named + [f"tf:{f}" for f in frames]
    if found:
        msg = f"{inv.path}: the end-effector is ambiguous ({_listing(found)}); choose one with `ee` TOPIC or `ee` tf:FRAME"
        raise RoleError(msg)
    poses = sorted(inv.poses)
    msg = (
        f"{inv.path}: no end-effector found: no franka_msgs robot state, no pose topic named like an "
        f"end-effector and no TF frame like *_hand, *_EE or *tcp* (pose topics: {_listing(poses)}); "
        "name it with `ee` TOPIC or `ee` tf:FRAME"
    )
    raise RoleError(msg)


def ee_frame_id(inv: Inventory, ee: Source) -> str:
    """The frame the EE source is expressed in (the default base)."""
    if ee.kind == "tf":
        chain = list(reversed(inv.tf.ancestors(ee.name)))
        for frame in chain:
            if BASE_FRAME.search(frame):
                return frame
        return chain[0] if chain else ee.name
    series = inv.poses[ee.name]
    if is_robot_state(series.msgtype) and not series.frame_id:
        # A robot state with no frame id (FrankaState) is in the arm's O frame: its link0.
        link0 = [f for f in inv.tf.frames if _ROBOT_LINK0.search(f)]
        if len(link0) > 1:
            msg = f"{inv.path}: the TF tree names several arms ({_listing(link0)}); choose the base with `base` FRAME"
            raise RoleError(msg)
        return link0[0] if link0 else "panda_link0"
    return series.frame_id or "base"


def resolve_base(inv: Inventory, spec: RoleSpec, ee: Source) -> str:
    """The base frame (flag, else the EE source's frame)."""
    default = ee_frame_id(inv, ee)
    if spec.base:
        base = spec.base.lstrip("/")
        if base != default and base not in inv.tf:
            msg = (
                f"{inv.path}: `base` {spec.base}: no such TF frame and not the frame of the end-effector "
                f"({default}); frames here: {_listing(inv.tf.frames)}"
            )
            raise RoleError(msg)
        return base
    return default


def robot_frames(inv: Inventory, base: str, tip: str | None) -> set[str]:
    """TF frames that belong to the robot.

    The chain from the base to the end-effector and every frame below a frame
    of that chain other than the base (links, fingers, ``panda_EE``,
    ``panda_K``). When the end-effector is no TF frame (a FrankaState topic)
    and no TF frame stands for it, an arm's base ``PREFIX_link0`` still names
    its links: the frames under the base whose names start with ``PREFIX``.
    """
    tree = inv.tf
    stop = {base, *tree.ancestors(base)}
    chain: set[str] = set()
    if tip is not None and tip in tree:
        chain.add(tip)
        for frame in tree.ancestors(tip):
            if frame in stop:
                break
            chain.add(frame)
    elif _ROBOT_LINK0.search(base):
        prefix = base[: -len("link0")]
        chain = {
            f
            for f in tree.frames
            if f.startswith(prefix) and f not in stop and tree.is_descendant(f, base)
        }
    return {f for f in tree.frames if f in chain or any(a in chain for a in tree.ancestors(f))}


def ee_tip(inv: Inventory, ee: Source) -> str | None:
    """The TF frame that stands for the end-effector, if the TF tree has one."""
    if ee.kind == "tf":
        return ee.name
    child = inv.poses[ee.name].child_frame_id if ee.name in inv.poses else ""
    if child and child in inv.tf:
        return child
    return next(iter(ee_frame_candidates(inv)), None)


def resolve_frames(
    inv: Inventory, spec: RoleSpec, ee: Source, base: str
) -> tuple[dict[str, Source], str | None, dict[str, str]]:
    """Candidate frames by name, the robot's TF tip, and auto frames skipped with reasons."""
    tip = ee_tip(inv, ee)
    frames: dict[str, Source] = {}
    skipped: dict[str, str] = {}
    if spec.frames:
        for flag in spec.frames:
            name, _, value = flag.partition("=") if "=" in flag else ("", "", flag)
            source = Source.parse(value)
            if source.kind == "tf":
                if source.name not in inv.tf:
                    msg = f"{inv.path}: `frame` {flag}: no TF frame {source.name!r}; frames here: {_listing(inv.tf.frames)}"
                    raise RoleError(msg)
                name = name or source.name
            else:
                topic = inv.find_topic(source.name)
                if topic is None or topic not in inv.poses:
                    why = (
                        "no such topic"
                        if topic is None
                        else f"it is {inv.msgtype(topic)}, not a pose"
                    )
                    msg = f"{inv.path}: `frame` {flag}: {why}; pose topics here: {_listing(sorted(inv.poses))}"
                    raise RoleError(msg)
                source = Source("topic", topic)
                name = name or frame_name_for_topic(topic, inv.poses[topic].child_frame_id)
            if name == base:
                msg = f"{inv.path}: `frame` {flag}: {name!r} is the base frame, which is always a candidate"
                raise RoleError(msg)
            unconnected = _unconnected(inv, source, base)
            if unconnected:
                msg = f"{inv.path}: `frame` {flag}: {unconnected}; record the transform (e.g. on /tf_static) or choose `base`"
                raise RoleError(msg)
            if name in frames:
                msg = f"{inv.path}: `frame` {flag}: the name {name!r} is given twice; name them NAME=TOPIC"
                raise RoleError(msg)
            frames[name] = source
        return frames, tip, skipped

    derived: dict[str, list[str]] = {}
    for topic, series in sorted(inv.poses.items()):
        if topic == ee.name or is_robot_state(series.msgtype):
            continue
        derived.setdefault(frame_name_for_topic(topic, series.child_frame_id), []).append(topic)
    for name, topics in derived.items():
        if len(topics) > 1:
            msg = (
                f"{inv.path}: topics {_listing(topics)} would all be called {name!r}; "
                "name the candidate frames with `frame` NAME=TOPIC"
            )
            raise RoleError(msg)
        if name == base:
            skipped[name] = f"{topics[0]} is named like the base frame"
            continue
        unconnected = _unconnected(inv, Source("topic", topics[0]), base)
        if unconnected:
            skipped[name] = f"{topics[0]}: {unconnected}"
            continue
        frames[name] = Source("topic", topics[0])
    tree = inv.tf
    robot = robot_frames(inv, base, tip)
    static_above_base = (
        {a for a in tree.ancestors(base) if tree.is_static_between(a, base)}
        if base in tree
        else set()
    )
    for frame in tree.frames:
        if frame == base or frame in robot or frame in static_above_base or frame in frames:
            continue
        if not tree.connected(frame, base):
            skipped[frame] = f"the TF tree does not connect it to {base}"
            continue
        frames[frame] = Source("tf", frame)
    return frames, tip, skipped


def _unconnected(inv: Inventory, source: Source, base: str) -> str | None:
    """Why a frame's poses cannot be brought into the base frame, or None."""
    parent = source.name if source.kind == "tf" else (inv.poses[source.name].frame_id or base)
    if parent == base or inv.tf.connected(parent, base):
        return None
    return f"its poses are in {parent!r}, which the TF tree does not connect to {base!r}"


def resolve_roles(inv: Inventory, spec: RoleSpec) -> Roles:
    """Every role of a recording (gripper first: without one there is nothing to learn).

    Raises:
        RoleError: A role is missing or ambiguous.
    """
    # Every role that can be looked for is: a recording missing several says so at once,
    # rather than one per run (the base needs the end-effector, the frames the base).
    problems: list[RoleError] = []

    def attempt(find: Callable[[], T]) -> T | None:
        try:
            return find()
        except RoleError as err:
            problems.append(err)
            return None

    gripper = attempt(lambda: resolve_gripper(inv, spec))
    ee = attempt(lambda: resolve_ee(inv, spec))
    base = attempt(lambda: resolve_base(inv, spec, ee)) if ee is not None else None
    found = (
        attempt(lambda: resolve_frames(inv, spec, ee, base))
        if ee is not None and base is not None
        else None
    )
    if problems:
        if len(problems) == 1:
            raise problems[0]
        msg = f"{inv.path}: {len(problems)} roles are missing"
        raise RoleError(msg, [p.message.removeprefix(f"{inv.path}: ") for p in problems])
    if gripper is None or ee is None or base is None or found is None:  # pragma: no cover
        msg = f"{inv.path}: a role was not found"  # every failure above raised
        raise RoleError(msg)
    frames, tip, skipped = found
    return Roles(ee=ee, gripper=gripper, base=base, frames=frames, robot_tip=tip, skipped=skipped)
