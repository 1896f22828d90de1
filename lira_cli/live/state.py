"""The latest pose of every role, read live from the task's topics and TF.

The roles are the ones the task's demonstrations used (``roles`` in the
task), as ``--ee``, ``--frame`` and ``--base`` may change them. Messages are
turned into numbers by the same ``extract/`` registries that read
recordings (:data:`~lira_cli.extract.POSE_READERS`,
:data:`~lira_cli.extract.TF_READERS`, the gripper accumulators). Times are
this computer's monotonic clock at receipt, so that clocks of the robot
computer and of lira need not agree.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from dataclasses import dataclass
from typing import Any, Generic, TypeVar

import numpy as np

from ..demo.roles import RoleSpec, Source, frame_name_for_topic
from ..errors import UsageError
from ..extract import (
    FINGER_JOINT,
    JOINT_STATE_TYPES,
    POSE_READERS,
    TF_READERS,
    JointStateAccumulator,
    ScalarAccumulator,
    is_robot_state,
)
from ..extract.wrench import WRENCH_READERS
from ..geometry.tracks import GripperTrack
from ..geometry.transforms import (
    FloatArray,
    invert_transforms,
    normalize_quaternions,
    transforms_from_pq,
)
from ..model import TaskModel
from ..query import Scene
from .client import FoxgloveClient, Handler, LiveError

TF_TOPICS = ("/tf", "/tf_static")
T = TypeVar("T")
#: Seconds of end-effector, force and gripper samples kept.
HISTORY = 30.0


@dataclass(frozen=True)
class LiveRoles:
    """Where each role comes from, live."""

    base: str
    ee: Source
    gripper: str
    frames: dict[str, Source]

    def topics(self, robot: bool) -> list[str]:
        """The topics to subscribe to (TF apart); the robot's own only with ``robot``."""
        sources = list(self.frames.values()) + ([self.ee] if robot else [])
        topics = [s.name for s in sources if s.kind == "topic"]
        if robot and self.gripper:
            topics.append(self.gripper)
        return list(dict.fromkeys(topics))


def task_roles(model: TaskModel, spec: RoleSpec) -> LiveRoles:
    """The task's roles (its last demonstration's), with the flags' changes.

    Raises:
        UsageError: ``--base`` names another frame than the task's.
    """
    if spec.base and spec.base.lstrip("/") != model.base_frame:
        msg = f"--base {spec.base} is not the task's base frame {model.base_frame}"
        raise UsageError(msg)
    roles = model.demonstrations[-1].roles if model.demonstrations else None
    frames = {n: Source.parse(s) for n, s in (roles.frames.items() if roles else ())}
    for text in spec.frames:
        name, _, source = text.partition("=") if "=" in text else ("", "", text)
        parsed = Source.parse(source)
        frames[
            name or (parsed.name if parsed.kind == "tf" else frame_name_for_topic(parsed.name))
        ] = parsed
    ee = Source.parse(spec.ee or (roles.ee if roles else ""))
    gripper = spec.gripper or (roles.gripper if roles else "")
    return LiveRoles(model.base_frame, ee, gripper, frames)


def _transform(values: Any, reader_arrays: Any) -> FloatArray | None:
    positions, quats = reader_arrays(np.asarray(values, dtype=np.float64)[np.newaxis])
    if not (np.isfinite(positions).all() and np.isfinite(quats).all()):
        return None
    unit, _ = normalize_quaternions(quats)
    return np.asarray(transforms_from_pq(positions, unit)[0], dtype=np.float64)


class Samples(Generic[T]):
    """Time-stamped samples of one stream, the last :data:`HISTORY` seconds.

    The client's reader thread adds while the robot loop reads: each sample is
    one ``(time, value)`` pair, and adding, reading and counting hold one lock,
    so a reader never sees a time without its value.
    """

    def __init__(self) -> None:
        self._pairs: deque[tuple[float, T]] = deque()
        self._lock = threading.Lock()

    def add(self, t: float, value: T) -> None:
        with self._lock:
            self._pairs.append((t, value))
            while self._pairs[0][0] < t - HISTORY:
                self._pairs.popleft()

    def since(self, t0: float) -> tuple[FloatArray, list[T]]:
        """The times and values of the samples received at ``t0`` or later."""
        with self._lock:
            pairs = [pair for pair in self._pairs if pair[0] >= t0]
        return np.array([t for t, _ in pairs], dtype=np.float64), [v for _, v in pairs]

    def latest(self) -> T | None:
        """The last value received, None before the first."""
        with self._lock:
            return self._pairs[-1][1] if self._pairs else None

    def __len__(self) -> int:
        with self._lock:
            return len(self._pairs)


class LiveState:
    """The latest poses of the frames, the end-effector, the force and the gripper.

    Args:
        client: The connection.
        roles: Where each role comes from.
        robot: Also read the end-effector, its force estimate and the gripper.
    """

    def __init__(self, client: FoxgloveClient, roles: LiveRoles, robot: bool = False) -> None:
        self.client = client
        self.roles = roles
        self.robot = robot
        self._lock = threading.Lock()
        self._poses: dict[str, tuple[str, FloatArray]] = {}
        self._edges: dict[str, tuple[str, FloatArray]] = {}
        self.ee: Samples[FloatArray] = Samples()
        self.force: Samples[FloatArray] = Samples()
        self.gripper: Samples[float] = Samples()
        self.binary = False
        self.has_force = False
        self.subscribed: set[str] = set()

    def subscribe(self) -> None:
        """Subscribe to every topic the roles may need (and TF) that the server advertises, now
        and whenever it advertises more: nothing waits for a topic the scene can do without
        (``/tf`` where every frame comes from its own topic), and one advertised late is
        still taken."""
        self.client.watch(self._subscribe_advertised)
        self._subscribe_advertised()

    def _subscribe_advertised(self) -> None:
        for topic in [*self.roles.topics(self.robot), *TF_TOPICS]:
            if topic in self.client.channels and topic not in self.subscribed:
                self.subscribed.add(topic)
                self.client.subscribe(topic, self._handler(topic))

    def _handler(self, topic: str) -> Handler:
        if topic in TF_TOPICS:
            return self._on_tf

        def on_message(msgtype: str, msg: Any, at: float) -> None:
            self._on_topic(topic, msgtype, msg, at)

        return on_message

    # --- messages in (the client's reader thread) ------------------------------------

    def _on_tf(self, msgtype: str, msg: Any, at: float) -> None:
        reader = TF_READERS.get(msgtype)
        if reader is None:
            return
        with self._lock:
            for _, parent, child, values in reader(msg):
                transform = _transform(values, lambda v: (v[:, :3], v[:, 3:]))
                if transform is not None:
                    self._edges[child] = (parent, transform)
        if self.robot and self.roles.ee.kind == "tf":
            ee = self.pose_of(self.roles.ee)
            if ee is not None:
                self.ee.add(at, ee)

    def _on_topic(self, topic: str, msgtype: str, msg: Any, at: float) -> None:
        if topic == self.roles.gripper:
            self._on_gripper(msgtype, msg, at)
        reader = POSE_READERS.get(msgtype)
        if reader is None:
            return
        _, frame_id, values = reader.sample(msg)
        transform = _transform(values, reader.arrays)
        if transform is None:
            return
        if not frame_id and is_robot_state(msgtype):
            frame_id = self.roles.base  # an arm's state is in its base (link0) frame
        with self._lock:
            self._poses[topic] = (frame_id.lstrip("/"), transform)
        if self.robot and self.roles.ee == Source("topic", topic):
            ee = self.pose_of(self.roles.ee)
            if ee is not None:
                self.ee.add(at, ee)
            force = WRENCH_READERS.get(msgtype)
            if force is not None:
                self.has_force = True
                self.force.add(at, np.array(force(msg), dtype=np.float64))

    def _on_gripper(self, msgtype: str, msg: Any, at: float) -> None:
        accumulator: JointStateAccumulator | ScalarAccumulator
        if msgtype in JOINT_STATE_TYPES:
            accumulator = JointStateAccumulator(FINGER_JOINT)
        else:
            self.binary = msgtype == "std_msgs/Bool"
            accumulator = ScalarAccumulator(self.binary)
        accumulator.add(msg, at, 0)
        _, values = accumulator.arrays()
        if len(values):
            self.gripper.add(at, float(values[0]))

    # --- what the query reads --------------------------------------------------------

    def _to_root(self, frame: str) -> tuple[str, FloatArray]:
        transform = np.eye(4)
        seen = {frame}
        while frame in self._edges:
            parent, edge = self._edges[frame]
            transform = edge @ transform
            if parent in seen:
                break
            seen.add(parent)
            frame = parent
        return frame, transform

    def _in_base(self, frame: str) -> FloatArray | None:
        frame = frame.lstrip("/")
        if frame == self.roles.base:
            return np.eye(4)
        root, frame2root = self._to_root(frame)
        base_root, base2root = self._to_root(self.roles.base)
        if root != base_root:
            return None
        return np.asarray(
            invert_transforms(base2root[np.newaxis])[0] @ frame2root, dtype=np.float64
        )

    def pose_of(self, source: Source) -> FloatArray | None:
        """The latest pose of a source in the base frame, None while unknown."""
        with self._lock:
            if source.kind == "tf":
                return self._in_base(source.name)
            latest = self._poses.get(source.name)
            if latest is None:
                return None
            frame_id, transform = latest
            parent = self._in_base(frame_id or self.roles.base)
            return None if parent is None else np.asarray(parent @ transform, dtype=np.float64)

    def frames_in_base(self) -> dict[str, FloatArray]:
        """Every frame whose pose in the base frame is known now."""
        poses = {name: self.pose_of(source) for name, source in self.roles.frames.items()}
        return {name: pose for name, pose in poses.items() if pose is not None}

    def why_missing(self, name: str) -> str:
        """Why a frame has no pose yet."""
        source = self.roles.frames[name]
        if source.kind == "topic":
            if source.name not in self.client.channels:
                return f"{name} ({source.name}: not advertised by the server)"
            if source.name not in self._poses:
                return f"{name} ({source.name}: no message yet)"
            return f"{name} ({source.name}: TF does not connect {self._poses[source.name][0]!r} to {self.roles.base})"
        return f"{name} (tf:{source.name}: not connected to {self.roles.base} on /tf or /tf_static)"

    def wait_scene(self, timeout: float, source: str) -> Scene:
        """The scene once every frame has a pose.

        Raises:
            LiveError: Frames still without a pose after ``timeout`` seconds (named).
        """
        deadline = time.monotonic() + timeout
        while True:
            self.client.check()
            frames = self.frames_in_base()
            missing = [n for n in self.roles.frames if n not in frames]
            if not missing:
                return Scene(source, self.roles.base, frames)
            if time.monotonic() >= deadline:
                reasons = ", ".join(self.why_missing(n) for n in missing)
                msg = f"{source}: no pose within {timeout:g} s for frames {reasons}; check that they publish, or wait longer (--wait)"
                raise LiveError(msg)
            time.sleep(0.02)

    def gripper_track(self, t0: float) -> GripperTrack:
        """The gripper samples since ``t0``."""
        times, values = self.gripper.since(t0)
        return GripperTrack(times, np.array(values, dtype=np.float64), self.binary)


__all__ = ["LiveRoles", "LiveState", "Samples", "task_roles"]
