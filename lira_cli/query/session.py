"""Disambiguation in a new scene (Algorithm 1 and C.3 of the paper) as a state machine.

A :class:`Session` walks the task's segments in a scene. For each it
projects the valid candidates into the base frame, groups goals that
coincide, and either resolves the segment (one group) or proposes the largest
group and waits for an :class:`~lira_cli.model.Answer`. Every answer
eliminates candidates in the session's copy of the model (reason
``feedback``) and is appended to its history. The session prints nothing and
reads nothing: the text prompt and the JSON-lines protocol drive it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from datetime import datetime, timezone
from typing import Literal

import numpy as np
import numpy.typing as npt
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from ..errors import SceneError
from ..geometry.transforms import (
    DEGENERATE_LENGTH,
    FloatArray,
    invert_transforms,
    mean_quaternion,
    pair_frames,
    pq_from_transforms,
)
from ..learn.pipeline import pose_arrays
from ..model.task import (
    Answer,
    Candidate,
    HistoryEntry,
    Plan,
    PlanSegment,
    Pose,
    Segment,
    TaskModel,
)
from .scene import Scene

Feedback = Literal["label", "push", "move"]
BoolArray = npt.NDArray[np.bool_]


@dataclass(frozen=True)
class QuerySettings:
    """How goals are grouped and how the teacher answers."""

    grouping_distance: float = 0.05
    grouping_angle: float | None = None
    feedback: Feedback = "label"
    move_tolerance: float | None = None

    @property
    def move_radius(self) -> float:
        """How close a move must end to a group's goal (default twice the grouping distance)."""
        return (
            self.move_tolerance if self.move_tolerance is not None else 2.0 * self.grouping_distance
        )


# --- Projection and grouping: arrays in, arrays out ---------------------------


def project_goals(
    candidates: Sequence[Candidate], frame2base: dict[str, FloatArray], base: str
) -> tuple[FloatArray, FloatArray, BoolArray]:
    """Project candidates' relative goals into the base frame with the frames' current poses.

    Args:
        candidates: Candidates of one segment.
        frame2base: Current ``(4, 4)`` pose of every frame present, by name.
        base: The base frame (always present, the identity).

    Returns:
        ``(positions (n, 3), quaternions (n, 4), available (n,))``; a candidate is
        unavailable when one of its frames is absent, or a pair's two frames
        coincide in this scene. Unavailable rows are NaN.
    """
    n = len(candidates)
    positions = np.full((n, 3), np.nan)
    quats = np.full((n, 4), np.nan)
    available = np.zeros(n, dtype=bool)
    poses = dict(frame2base)
    poses[base] = np.eye(4)
    goals = pose_arrays([c.relative_goal for c in candidates]) if n else np.zeros((0, 4, 4))
    for i, candidate in enumerate(candidates):
        if not all(f in poses for f in candidate.frames):
            continue
        if len(candidate.frames) == 1:
            goal2base = poses[candidate.frames[0]] @ goals[i]
        else:
            a, b = (poses[f][:3, 3][np.newaxis] for f in candidate.frames)
            pair2base, lengths = pair_frames(a, b)
            if lengths[0] <= DEGENERATE_LENGTH:
                continue
            # The stored x is a proportion of |ab|: the goal keeps its place along the line.
            local = goals[i].copy()
            local[0, 3] *= lengths[0]
            goal2base = pair2base[0] @ local
        p, q = pq_from_transforms(goal2base[np.newaxis])
        positions[i], quats[i], available[i] = p[0], q[0], True
    return positions, quats, available


def group_goals(
    positions: FloatArray, quats: FloatArray, distance: float, angle: float | None = None
) -> npt.NDArray[np.int64]:
    """Connected components of goals closer than ``distance`` (and ``angle`` rad, if given).

    Returns:
        ``(n,)`` group labels, numbered in order of first appearance.
    """
    n = len(positions)
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    gaps = np.linalg.norm(positions[:, np.newaxis] - positions[np.newaxis], axis=2)
    close = gaps < distance
    if angle is not None:
        dots = np.abs(quats @ quats.T).clip(max=1.0)
        close &= 2.0 * np.arccos(dots) < angle
    _, labels = connected_components(csr_matrix(close), directed=False)
    # Renumber by first member so group order follows model order.
    order = {label: i for i, label in enumerate(dict.fromkeys(labels.tolist()))}
    return np.array([order[label] for label in labels.tolist()], dtype=np.int64)


# --- Events ----------------------------------------------------------------


def _pose(position: FloatArray, quat: FloatArray) -> Pose:
    return Pose(
        position=(float(position[0]), float(position[1]), float(position[2])),
        orientation=(float(quat[0]), float(quat[1]), float(quat[2]), float(quat[3])),
    )


@dataclass
class Group:
    """Candidates whose goals coincide in the scene."""

    members: list[int]
    goal: Pose
    frames: list[list[str]]
    variance: float

    @property
    def position(self) -> FloatArray:
        """The group's goal position."""
        return np.array(self.goal.position)


@dataclass(frozen=True)
class Ask:
    """A question: is the proposed group's goal the right one?"""

    segment: int
    action: str
    goal: Pose
    group: list[list[str]]
    groups_left: int
    feedback: Feedback


@dataclass(frozen=True)
class Resolved:
    """A segment's goal is settled (``group`` None when the teacher skipped it)."""

    segment: int
    group: list[list[str]] | None
    goal: Pose | None
    asked: bool


@dataclass(frozen=True)
class Invalid:
    """An answer that could not be used; the same question stands."""

    message: str


@dataclass(frozen=True)
class Done:
    """Every segment has been handled."""

    questions: int


Event = Ask | Resolved | Invalid | Done


@dataclass
class _Carried:
    frame: str
    frame_in_ee: FloatArray


@dataclass
class Session:
    """One query of a task in a scene.

    Args:
        model: The task; the session works on a copy (:attr:`model`).
        scene: Frame poses of the scene, in the task's base frame.
        settings: Grouping and feedback.

    Attributes:
        notes: Warnings for the teacher (frames missing from the scene, a
            frame lost with a skipped grasp), added as they arise.
        remarks: Plain notes (scene frames the task does not know).

    Raises:
        SceneError: The scene is in another base frame or names none of the task's frames.
    """

    model: TaskModel
    scene: Scene
    settings: QuerySettings = field(default_factory=QuerySettings)
    notes: list[str] = field(default_factory=list)
    remarks: list[str] = field(default_factory=list)
    questions: int = 0

    def __post_init__(self) -> None:
        self.model = self.model.model_copy(deep=True)
        scene, model = self.scene, self.model
        if scene.base_frame != model.base_frame:
            msg = (
                f"{scene.source}: the scene is in {scene.base_frame!r} but the task is in "
                f"{model.base_frame!r}; give the poses in {model.base_frame}"
            )
            raise SceneError(msg)
        known = [f for f in model.frames[1:] if f in scene.frames]
        unknown = sorted(f for f in scene.frames if f not in model.frames)
        if model.base_frame in scene.frames and not np.allclose(
            scene.frames[model.base_frame], np.eye(4), atol=1e-6
        ):
            self.notes.append(
                f"{scene.source}: the pose given for the base frame {model.base_frame} is ignored: "
                "every pose of a scene is in the base frame, whose own pose is the identity"
            )
        if not known:
            msg = (
                f"{scene.source}: the scene names none of the task's frames "
                f"({', '.join(model.frames[1:]) or 'none'}); it has {', '.join(unknown) or 'no frames'}"
            )
            raise SceneError(msg)
        missing = [f for f in model.frames[1:] if f not in scene.frames]
        if missing:
            self.notes.append(
                f"{scene.source}: frames {', '.join(missing)} are not in the scene; candidates "
                "that depend on them are not used here (they stay valid in the task)"
            )
        if unknown:
            self.remarks.append(
                f"{scene.source}: scene frames {', '.join(unknown)} are not in the task; ignored"
            )
        self.poses: dict[str, FloatArray] = {f: scene.frames[f] for f in known}
        self.plan: list[PlanSegment] = []
        self._carried: list[_Carried] = []
        self._index = 0
        self._groups: list[Group] = []
        self._proposed: int | None = None
        self._asked = False
        self._pending: Ask | None = None
        #: Events of a call that then failed with a SceneError, for the front end to show.
        self.unsent: list[Event] = []

    # -- public interface ------------------------------------------------

    @property
    def finished(self) -> bool:
        """True when every segment has been handled."""
        return self._index >= len(self.model.segments)

    @property
    def pending(self) -> Ask | None:
        """The question waiting for an answer, if any."""
        return self._pending

    @property
    def groups(self) -> list[Group]:
        """The groups of the current segment (for drawing a map)."""
        return list(self._groups)

    @property
    def carried(self) -> list[str]:
        """Frames in the gripper during the current segment."""
        return [c.frame for c in self._carried]

    @property
    def proposed(self) -> Group | None:
        """The group proposed in the pending question."""
        return (
            self._groups[self._proposed] if self._proposed is not None and self._pending else None
        )

    def start(self) -> list[Event]:
        """Events up to the first question (or to the end, when nothing is ambiguous)."""
        return self._run()

    def answer(self, answer: Answer) -> list[Event]:
        """Apply the teacher's answer to the pending question; events up to the next question."""
        if self._pending is None or self._proposed is None:
            return [Invalid("there is no question to answer")]
        kind = answer.kind
        if kind == "yes":
            return self._keep(self._proposed, answer)
        if kind == "skip":
            self._record(answer, [])
            return self._run(self._resolve(None))
        if kind == "no":
            return self._reject({self._proposed}, answer, next_group=None)
        if kind == "push":
            return self._push(answer)
        return self._move(answer)

    def plan_document(self, task: str) -> Plan:
        """The plan so far."""
        return Plan(
            task=task, scene=self.scene.source, base_frame=self.model.base_frame, segments=self.plan
        )

    # -- segment handling --------------------------------------------------

    @property
    def _segment(self) -> Segment:
        return self.model.segments[self._index]

    def _live_poses(self) -> dict[str, FloatArray]:
        carried = {c.frame for c in self._carried}
        return {f: p for f, p in self.poses.items() if f not in carried}

    def _candidate_groups(self) -> list[Group]:
        segment = self._segment
        valid = [i for i, c in enumerate(segment.candidates) if c.status == "valid"]
        candidates = [segment.candidates[i] for i in valid]
        positions, quats, available = project_goals(
            candidates, self._live_poses(), self.model.base_frame
        )
        if not candidates:
            msg = (
                f"{self.scene.source}: segment {segment.index} has no valid candidate left in the task "
                "(every one was eliminated); learn the task again"
            )
            raise SceneError(msg)
        if not available.any():
            live = self._live_poses()
            missing = sorted(
                {
                    f
                    for c in candidates
                    for f in c.frames
                    if f not in live and f != self.model.base_frame
                }
            )
            why = (
                f"they need {', '.join(missing)}, which the scene does not have (or which is in the gripper)"
                if missing
                else "their pairs of frames coincide in this scene"
            )
            msg = f"{self.scene.source}: segment {segment.index} has no valid candidate in this scene: {why}"
            raise SceneError(msg)
        rows = np.flatnonzero(available)
        labels = group_goals(
            positions[rows],
            quats[rows],
            self.settings.grouping_distance,
            self.settings.grouping_angle,
        )
        groups = []
        for label in range(int(labels.max()) + 1):
            members = rows[labels == label]
            chosen = [candidates[m] for m in members]
            variances = [c.variance for c in chosen if c.variance is not None]
            groups.append(
                Group(
                    members=[valid[m] for m in members],
                    goal=_pose(positions[members].mean(axis=0), mean_quaternion(quats[members])),
                    frames=[list(c.frames) for c in chosen],
                    variance=min(variances) if variances else 0.0,
                )
            )
        return groups

    def _order(self) -> list[int]:
        """Groups from the most likely: largest, then lower variance, then model order."""
        return sorted(
            range(len(self._groups)),
            key=lambda g: (
                -len(self._groups[g].members),
                self._groups[g].variance,
                min(self._groups[g].members),
            ),
        )

    def _run(self, events: list[Event] | None = None) -> list[Event]:
        """Resolve what needs no question; stop at the next one (events so far first)."""
        events = list(events or [])
        while not self.finished:
            if not self._groups:
                try:
                    self._groups = self._candidate_groups()
                except SceneError:
                    # What happened before the dead end is still news for the front end.
                    self.unsent = events
                    raise
                self._asked = False
            if len(self._groups) == 1:
                events += self._resolve(self._groups[0])
                continue
            if self._proposed is None:
                self._proposed = self._order()[0]
            events.append(self._ask())
            return events
        events.append(Done(self.questions))
        return events

    def _ask(self) -> Ask:
        assert self._proposed is not None
        group = self._groups[self._proposed]
        self.questions += 1
        self._asked = True
        self._pending = Ask(
            segment=self._segment.index,
            action=self._segment.action_at_end,
            goal=group.goal,
            group=group.frames,
            groups_left=len(self._groups),
            feedback=self.settings.feedback,
        )
        return self._pending

    def _eliminate(self, groups: set[int]) -> list[list[str]]:
        eliminated = []
        for g in sorted(groups):
            for m in self._groups[g].members:
                candidate = self._segment.candidates[m]
                candidate.status = "eliminated"
                candidate.reason = "feedback"
                eliminated.append(list(candidate.frames))
        return eliminated

    def _record(self, answer: Answer, eliminated: list[list[str]]) -> None:
        assert self._proposed is not None
        self.model.history.append(
            HistoryEntry(
                timestamp=datetime.now(timezone.utc).isoformat(timespec="seconds"),
                scene=self.scene.source,
                segment=self._segment.index,
                feedback=self.settings.feedback,
                proposed=self._groups[self._proposed].frames,
                answer=answer,
                eliminated=eliminated,
            )
        )

    def _keep(self, keep: int, answer: Answer) -> list[Event]:
        others = set(range(len(self._groups))) - {keep}
        self._record(answer, self._eliminate(others))
        return self._run(self._resolve(self._groups[keep]))

    def _reject(self, rejected: set[int], answer: Answer, next_group: int | None) -> list[Event]:
        self._record(answer, self._eliminate(rejected))
        remaining = [g for i, g in enumerate(self._groups) if i not in rejected]
        chosen = self._groups[next_group] if next_group is not None else None
        self._groups = remaining
        self._pending = None
        if len(remaining) == 1:
            return self._run(self._resolve(remaining[0]))
        self._proposed = remaining.index(chosen) if chosen is not None else None
        return self._run()

    def _push(self, answer: Answer) -> list[Event]:
        assert self._proposed is not None
        direction = np.array(answer.direction or (0.0, 0.0, 0.0))
        largest = float(np.abs(direction).max()) if np.isfinite(direction).all() else 0.0
        if largest > 0.0:
            direction /= largest  # only the direction counts; this keeps huge values finite
        length = float(np.linalg.norm(direction))
        if largest == 0.0 or length < 1e-9:
            return [
                Invalid(
                    "a push needs a direction of non-zero length, e.g. push +x or push 0.1 0 0"
                ),
                self._pending_again(),
            ]
        direction /= length
        origin = self._groups[self._proposed].position
        ahead = {
            i: float(
                np.dot(g.position - origin, direction)
                / max(np.linalg.norm(g.position - origin), 1e-12)
            )
            for i, g in enumerate(self._groups)
            if i != self._proposed and np.dot(g.position - origin, direction) > 0
        }
        if not ahead:
            return [
                Invalid(
                    "no candidate goal lies in the direction pushed; push towards the right goal, or answer no"
                ),
                self._pending_again(),
            ]
        behind = set(range(len(self._groups))) - set(ahead)
        most_aligned = max(ahead, key=lambda i: ahead[i])
        return self._reject(behind, answer, next_group=most_aligned)

    def _move(self, answer: Answer) -> list[Event]:
        target = np.array(answer.position or (np.nan, np.nan, np.nan))
        if not np.isfinite(target).all():
            return [
                Invalid("a move needs a finite position X Y Z in the base frame"),
                self._pending_again(),
            ]
        distances = [float(np.linalg.norm(g.position - target)) for g in self._groups]
        nearest = int(np.argmin(distances))
        radius = self.settings.move_radius
        if distances[nearest] > radius:
            return [
                Invalid(
                    f"no candidate goal within {radius:.3f} m of ({target[0]:.3f} {target[1]:.3f} {target[2]:.3f}); "
                    f"the nearest is {distances[nearest]:.3f} m away ({', '.join('+'.join(f) for f in self._groups[nearest].frames)})"
                ),
                self._pending_again(),
            ]
        return self._keep(nearest, answer)

    def _pending_again(self) -> Ask:
        assert self._pending is not None
        return self._pending

    def _resolve(self, group: Group | None) -> list[Event]:
        segment = self._segment
        asked = self._asked
        self.plan.append(
            PlanSegment(
                index=segment.index,
                action_at_end=segment.action_at_end,
                status="resolved" if group is not None else "unresolved",
                goal=group.goal if group is not None else None,
                frames=group.frames if group is not None else [],
                asked=asked,
            )
        )
        self._advance_scene(group)
        event = Resolved(
            segment.index, group.frames if group else None, group.goal if group else None, asked
        )
        self._index += 1
        self._groups = []
        self._proposed = None
        self._pending = None
        self._asked = False
        return [event]

    # -- the simulated scene ------------------------------------------------

    def _advance_scene(self, group: Group | None) -> None:
        """Carry a grasped frame with the end-effector; leave it where it is released."""
        segment = self._segment
        goal = pose_arrays([group.goal])[0] if group is not None else None
        if segment.action_at_end == "grasp":
            grasped = self._grasped(goal)
            for frame in grasped:
                if goal is None:
                    self.notes.append(
                        f"segment {segment.index} was skipped: where {frame} is from now on is unknown"
                    )
                    self.poses.pop(frame, None)
                else:
                    self._carried.append(
                        _Carried(frame, invert_transforms(goal[np.newaxis])[0] @ self.poses[frame])
                    )
        elif segment.action_at_end == "release":
            for carried in self._carried:
                if goal is None:
                    self.notes.append(
                        f"segment {segment.index} was skipped: where {carried.frame} was put is unknown"
                    )
                    self.poses.pop(carried.frame, None)
                else:
                    self.poses[carried.frame] = goal @ carried.frame_in_ee
            self._carried = []

    def _grasped(self, goal: FloatArray | None) -> list[str]:
        following = self._index + 1
        if following < len(self.model.segments):
            learned = [
                f
                for prior in self.model.segments[following].priors
                if prior.name == "manipulated"
                for f in prior.frames
                if f in self.poses
            ]
            if learned:
                return learned
        if goal is None or not self.poses:
            return []
        names = list(self._live_poses())
        if not names:
            return []
        origins = np.array([self.poses[n][:3, 3] for n in names])
        return [names[int(np.argmin(np.linalg.norm(origins - goal[:3, 3], axis=1)))]]
