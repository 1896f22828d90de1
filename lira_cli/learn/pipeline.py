"""Candidates, inter-demonstration variance and priors (sections 3 and C of the paper).

Every segment gets one candidate per frame (the base included) and, with
``pairs``, one per pair of frames. A candidate's relative goal is the segment's
end-effector goal expressed in its frame, averaged over demonstrations.
Ranking and priors mark candidates ``eliminated`` with a reason; none is
removed.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from itertools import combinations
from pathlib import Path

import numpy as np

from ..demo.events import Thresholds, auto_thresholds
from ..demo.inventory import ProgressCallback
from ..demo.roles import RoleSpec
from ..demo.streams import DemoStreams, Settings, Warn, load_streams, segment_demonstration
from ..errors import DataError, RoleError, UsageError
from ..geometry.transforms import (
    DEGENERATE_LENGTH,
    FloatArray,
    geodesic_angles,
    identity_transforms,
    invert_transforms,
    mean_quaternion,
    pair_frames,
    pq_from_transforms,
    transforms_from_pq,
)
from ..model.task import (
    Candidate,
    Demonstration,
    Parameters,
    Pose,
    Prior,
    Reason,
    Segment,
    TaskModel,
)


def pose_arrays(poses: Sequence[Pose]) -> FloatArray:
    """``(n, 4, 4)`` transforms of model poses."""
    return transforms_from_pq(
        np.array([p.position for p in poses], dtype=np.float64).reshape(-1, 3),
        np.array([p.orientation for p in poses], dtype=np.float64).reshape(-1, 4),
    )


def candidate_frames(frames: Sequence[str], pairs: bool) -> list[tuple[str, ...]]:
    """Every candidate's frames in model order: singles, then pairs."""
    singles = [(f,) for f in frames]
    return singles + (list(combinations(frames, 2)) if pairs else [])


def frame_transforms(
    demo_segments: Sequence[tuple[Demonstration, int]], frame: str, base: str
) -> FloatArray:
    """``(n_demos, 4, 4)`` pose of ``frame`` in the base at the end of a segment of each demonstration."""
    if frame == base:
        return identity_transforms(len(demo_segments))
    return pose_arrays([demo.segments[k].frame_poses[frame] for demo, k in demo_segments])


def relative_goals(
    ee2base: FloatArray, frames: tuple[str, ...], frame2base: dict[str, FloatArray]
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray | None]:
    """Goals in a candidate's frame, one row per demonstration.

    For a single frame, stored and metric positions are the same. For a pair,
    the stored x is a proportion of ``|ab|`` and the metric x is that
    proportion times the mean ``|ab|`` (so variances stay in m²).

    Returns:
        ``(stored_positions, metric_positions, quaternions, lengths)`` where
        ``lengths`` is None for a single frame.
    """
    if len(frames) == 1:
        goal_in_frame = invert_transforms(frame2base[frames[0]]) @ ee2base
        positions, quats = pq_from_transforms(goal_in_frame)
        return positions, positions, quats, None
    pair2base, lengths = pair_frames(
        frame2base[frames[0]][:, :3, 3], frame2base[frames[1]][:, :3, 3]
    )
    goal_in_pair = invert_transforms(pair2base) @ ee2base
    positions, quats = pq_from_transforms(goal_in_pair)
    stored = positions.copy()
    stored[:, 0] /= np.where(lengths > DEGENERATE_LENGTH, lengths, 1.0)
    metric = stored.copy()
    metric[:, 0] *= lengths.mean()
    return stored, metric, quats, lengths


@dataclass
class _Draft:
    frames: tuple[str, ...]
    goal: Pose
    variance: float | None
    spread: float | None
    reason: Reason | None = None


def _mean_pose(positions: FloatArray, quats: FloatArray) -> Pose:
    p = positions.mean(axis=0)
    q = mean_quaternion(quats)
    return Pose(
        position=(float(p[0]), float(p[1]), float(p[2])),
        orientation=(float(q[0]), float(q[1]), float(q[2]), float(q[3])),
    )


def build_segments(
    demos: Sequence[Demonstration],
    frames: Sequence[str],
    base: str,
    parameters: Parameters,
    previous: Sequence[Segment] = (),
) -> list[Segment]:
    """Candidates of every segment, ranked and filtered.

    Args:
        demos: Demonstrations with the same segments.
        frames: Candidate frames, the base first.
        base: The base frame.
        parameters: Thresholds (variance tolerance, pairs).
        previous: Segments of the model being extended: candidates the
            teacher eliminated stay eliminated.
    """
    n_segments = len(demos[0].segments)
    keys = candidate_frames(frames, parameters.pairs)
    drafts: list[list[_Draft]] = []
    for k in range(n_segments):
        demo_segments = [(demo, k) for demo in demos]
        ee2base = pose_arrays([demo.segments[k].ee_goal for demo in demos])
        frame2base = {f: frame_transforms(demo_segments, f, base) for f in frames}
        row = []
        for key in keys:
            stored, metric, quats, lengths = relative_goals(ee2base, key, frame2base)
            reason: Reason | None = None
            if lengths is not None and (lengths < DEGENERATE_LENGTH).any():
                reason = "degenerate-pair"
            variance = spread = None
            if len(demos) > 1:
                variance = float(np.trace(np.cov(metric, rowvar=False)))
                mean_q = mean_quaternion(quats)
                spread = float(np.sqrt(np.mean(geodesic_angles(quats, mean_q) ** 2)))
            row.append(_Draft(key, _mean_pose(stored, quats), variance, spread, reason))
        drafts.append(row)

    segments_priors: list[list[Prior]] = [[] for _ in range(n_segments)]
    # Manipulation prior (C.2): frames carried in segment k are not its goal; the
    # grasp that ends segment k-1 is the grasp of one of them.
    for k in range(n_segments):
        carried = sorted(set.intersection(*(set(d.segments[k].manipulated) for d in demos)))
        if not carried:
            continue
        segments_priors[k].append(
            Prior(
                name="manipulated",
                frames=carried,
                detail=f"{', '.join(carried)} moved with the closed gripper throughout the segment",
            )
        )
        for draft in drafts[k]:
            if draft.reason is None and set(draft.frames) & set(carried):
                draft.reason = "manipulated"
        if k > 0 and demos[0].segments[k - 1].action_at_end == "grasp":
            segments_priors[k - 1].append(
                Prior(
                    name="manipulation-prior",
                    frames=carried,
                    detail=f"the grasp is of {', '.join(carried)}, carried in segment {k + 1}",
                )
            )
            for draft in drafts[k - 1]:
                if draft.reason is None and not (
                    len(draft.frames) == 1 and draft.frames[0] in carried
                ):
                    draft.reason = "manipulation-prior"

    # What the teacher ruled out stays ruled out, and does not set the bar below.
    taught = {
        (seg.index, tuple(c.frames))
        for seg in previous
        for c in seg.candidates
        if c.reason == "feedback"
    }
    for k, row in enumerate(drafts):
        for draft in row:
            if (k + 1, draft.frames) in taught:
                draft.reason = "feedback"

    # Ranking (C.1): keep what is within the tolerance of the lowest variance.
    for row in drafts:
        variances = [d.variance for d in row if d.reason is None and d.variance is not None]
        if not variances:
            continue
        lowest = min(variances)
        for draft in row:
            if (
                draft.reason is None
                and draft.variance is not None
                and draft.variance > lowest + parameters.variance_tolerance
            ):
                draft.reason = "variance"

    segments = []
    for k, row in enumerate(drafts):
        candidates = []
        for draft in row:
            reason = draft.reason
            candidates.append(
                Candidate(
                    frames=list(draft.frames),
                    relative_goal=draft.goal,
                    variance=draft.variance,
                    rotation_spread=draft.spread,
                    status="valid" if reason is None else "eliminated",
                    reason=reason,
                )
            )
        first = demos[0].segments[k]
        segments.append(
            Segment(
                index=k + 1,
                action_at_end=first.action_at_end,
                gripper_closed=first.gripper_closed,
                duration=float(np.mean([d.segments[k].end - d.segments[k].start for d in demos])),
                priors=segments_priors[k],
                candidates=candidates,
            )
        )
    return segments


def check_agreement(demos: Sequence[Demonstration]) -> None:
    """All demonstrations must have the same segments (number and kind).

    Raises:
        DataError: With a table of each demonstration's events.
    """
    kinds = [tuple(s.action_at_end for s in d.segments) for d in demos]
    if len(set(kinds)) <= 1:
        return
    width = max(len(d.source) for d in demos)
    lines = [f"{'demonstration':<{width}}  segments  events (time: kind)"]
    for demo in demos:
        events = ", ".join(f"{e.time:.2f} s: {e.kind}" for e in demo.events) or "none"
        lines.append(f"{demo.source:<{width}}  {len(demo.segments):>8}  {events}")
    msg = (
        "the demonstrations disagree in their segments (number or kind of gripper events); "
        "record them again the same way, or tune --closed-below, --open-above and --min-dwell"
    )
    raise DataError(msg, lines)


def _parameters(settings: Settings, thresholds: Thresholds) -> Parameters:
    return Parameters(
        closed_below=thresholds.closed_below,
        open_above=thresholds.open_above,
        width_change=thresholds.width_change,
        min_dwell=settings.min_dwell,
        min_displacement=settings.min_displacement,
        manipulation_distance=settings.manipulation_distance,
        variance_tolerance=settings.variance_tolerance,
        max_gap=settings.max_gap,
        pairs=settings.pairs,
    )


def _common_frames(streams: Sequence[DemoStreams], spec: RoleSpec, warn: Warn) -> list[str]:
    names = [list(s.frames) for s in streams]
    common = [n for n in names[0] if all(n in other for other in names[1:])]
    for s, own in zip(streams, names, strict=True):
        missing = [n for n in own if n not in common]
        if missing:
            warn(
                f"{s.path}: frames {', '.join(missing)} are not in every demonstration; they are not candidates"
            )
    return common


def learn(
    paths: Sequence[Path],
    spec: RoleSpec,
    settings: Settings,
    *,
    into: TaskModel | None = None,
    given: frozenset[str] = frozenset(),
    warn: Warn = lambda _: None,
    progress: Callable[[Path], ProgressCallback | None] = lambda _: None,
) -> TaskModel:
    """Learn a task model from demonstrations (or add them to ``into``).

    Args:
        given: The settings the user named (the rest are defaults, or with
            ``into`` the task's own values).

    Raises:
        LiraError: Any bad input, with a message naming the file.
    """
    if into is not None:
        settings = _settings_of(into, settings, given)
    streams = [load_streams(path, spec, settings.max_gap, progress(path), warn) for path in paths]
    bases = {s.roles.base for s in streams} | ({into.base_frame} if into else set())
    if len(bases) > 1:
        listing = "; ".join(f"{s.path}: {s.roles.base}" for s in streams)
        msg = f"the demonstrations have different base frames ({listing}); choose one with --base"
        raise RoleError(msg)
    base = bases.pop()
    if into is not None:
        frames = into.frames[1:]
        for s in streams:
            missing = [f for f in frames if f not in s.frames]
            if missing:
                msg = (
                    f"{s.path}: frames {', '.join(missing)} of the task are not in this recording; "
                    "name them with --frame NAME=SOURCE"
                )
                raise RoleError(msg)
    else:
        frames = _common_frames(streams, spec, warn)
    if into is not None:
        p = into.parameters
        thresholds = Thresholds(p.closed_below, p.open_above, p.width_change)
    else:
        thresholds = auto_thresholds(
            [(str(s.path), s.gripper) for s in streams], settings.closed_below, settings.open_above
        )
    demos = list(into.demonstrations) if into else []
    for path, s in zip(paths, streams, strict=True):
        demo = segment_demonstration(s, str(path), thresholds, settings)
        demos.append(_only_frames(demo, frames))
    seen: dict[str, str] = {}
    for demo in demos:
        if demo.sha256 in seen:
            warn(
                f"{demo.source} is the same recording as {seen[demo.sha256]}: a demonstration counted "
                "twice makes every variance smaller than it is"
            )
        seen.setdefault(demo.sha256, demo.source)
    check_agreement(demos)
    parameters = _parameters(settings, thresholds)
    segments = build_segments(
        demos, [base, *frames], base, parameters, into.segments if into else ()
    )
    return TaskModel(
        base_frame=base,
        frames=[base, *frames],
        parameters=parameters,
        demonstrations=demos,
        segments=segments,
        history=list(into.history) if into else [],
    )


def _only_frames(demo: Demonstration, frames: Sequence[str]) -> Demonstration:
    """The demonstration with only the task's candidate frames."""
    wanted = set(frames)
    segments = [
        seg.model_copy(
            update={
                "frame_poses": {n: p for n, p in seg.frame_poses.items() if n in wanted},
                "manipulated": [n for n in seg.manipulated if n in wanted],
            }
        )
        for seg in demo.segments
    ]
    roles = demo.roles.model_copy(
        update={"frames": {n: s for n, s in demo.roles.frames.items() if n in wanted}}
    )
    return demo.model_copy(update={"segments": segments, "roles": roles})


def _settings_of(model: TaskModel, settings: Settings, given: frozenset[str]) -> Settings:
    """Settings for adding demonstrations: the task's own, except what may change.

    The settings that shape each demonstration's segments must stay as they
    were; the variance tolerance and pairs may change, since everything is
    recomputed from the stored observations.
    """
    p = model.parameters
    fixed = {
        "min_dwell": p.min_dwell,
        "min_displacement": p.min_displacement,
        "manipulation_distance": p.manipulation_distance,
        "max_gap": p.max_gap,
    }
    for name, learned in fixed.items():
        asked = getattr(settings, name)
        if name in given and asked != learned:
            flag = "--" + name.replace("_", "-")
            msg = (
                f"{flag} {asked:g} differs from the {learned:g} the task was learned with; "
                "segments of its demonstrations would not match: learn anew to change it"
            )
            raise UsageError(msg)
    for name in ("closed_below", "open_above"):
        asked, learned = getattr(settings, name), getattr(p, name)
        if name in given and asked != learned:
            flag = "--" + name.replace("_", "-")
            was = (
                f"the {learned:g} m the task was learned with"
                if learned is not None
                else "the automatic gripper events the task was learned with"
            )
            msg = f"{flag} {asked:g} differs from {was}: learn anew to change it"
            raise UsageError(msg)
    tolerance = (
        settings.variance_tolerance if "variance_tolerance" in given else p.variance_tolerance
    )
    return replace(settings, **fixed, variance_tolerance=tolerance, pairs=settings.pairs or p.pairs)
