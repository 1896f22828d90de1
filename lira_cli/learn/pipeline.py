"""Learning a task: demonstrations read, checked against each other, and turned into a model.

The passes over the candidates live beside this module: ``candidates``
(goals and variances), ``priors`` (eliminations before ranking) and
``ranking`` (the variance test). Nothing is removed: ruled-out candidates
stay in the model with their reason.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..demo.events import Thresholds, auto_thresholds
from ..demo.roles import RoleSpec
from ..demo.segmentation import segment_demonstration
from ..demo.settings import Settings
from ..demo.streams import DemoStreams, load_streams
from ..errors import DataError, ProgressCallback, RoleError, UsageError, Warn, plural
from ..fingerprint import Fingerprints
from ..model import Candidate, Demonstration, Parameters, Prior, Segment, TaskModel
from ..model.files import path_text
from ..parallel import ReadAhead
from .candidates import Draft, draft_candidates
from .diagnostics import disagreements, never_separated_warnings
from .priors import earlier_feedback, manipulation_prior
from .ranking import rank_by_variance
from .reading import start_reading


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
    drafts = [draft_candidates(demos, k, frames, base, parameters.pairs) for k in range(n_segments)]
    priors = manipulation_prior(demos, drafts)
    earlier_feedback(previous, drafts)
    for row in drafts:
        rank_by_variance(row, parameters.variance_tolerance, len(demos))
    return [_segment(demos, k, row, priors[k]) for k, row in enumerate(drafts)]


def _segment(
    demos: Sequence[Demonstration], k: int, row: list[Draft], priors: list[Prior]
) -> Segment:
    first = demos[0].segments[k]
    return Segment(
        index=k + 1,
        action_at_end=first.action_at_end,
        gripper_closed=first.gripper_closed,
        duration=float(np.mean([d.segments[k].end - d.segments[k].start for d in demos])),
        priors=priors,
        candidates=[
            Candidate(
                frames=list(draft.frames),
                relative_goal=draft.goal,
                variance=draft.variance,
                rotation_spread=draft.spread,
                status="valid" if draft.reason is None else "eliminated",
                reason=draft.reason,
            )
            for draft in row
        ],
    )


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
        "record them again the same way, or tune `closed_below`, `open_above` and `min_dwell`"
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
    force: bool = False,
    workers: int = 0,
    warn: Warn = lambda _: None,
    progress: Callable[[Path], ProgressCallback | None] = lambda _: None,
    fingerprints: Fingerprints | None = None,
    ahead: ReadAhead[DemoStreams] | None = None,
) -> TaskModel:
    """Learn a task model from demonstrations (or add them to ``into``).

    Args:
        given: The settings the user named (the rest are defaults, or with
            ``into`` the task's own values).
        force: Learn demonstrations that agree on no frame (with a warning).
        workers: Read the recordings in this many worker processes (0: here);
            the task is the same.
        fingerprints: The recordings' SHA-256, already being computed (the
            command starts it before its imports); by default computed here.
        ahead: The recordings, already being read in worker processes
            (:func:`.reading.start_reading`, which the command calls before its imports);
            by default read here.

    Raises:
        LiraError: Any bad input, with a message naming the file.
    """
    if into is not None:
        settings = _settings_of(into, settings, given)
    hashes = fingerprints or Fingerprints(paths)
    if ahead is None and workers >= 1:
        ahead = start_reading(paths, spec, settings.max_gap, workers)
    if ahead is not None:
        streams = ahead.results(warn, progress, meanwhile=hashes.wait)
    else:
        streams = [
            load_streams(path, spec, settings.max_gap, progress(path), warn) for path in paths
        ]
    streams = [replace(s, sha256=hashes(s.path)) for s in streams]
    _refuse_duplicates(streams, into)
    bases = {s.roles.base for s in streams} | ({into.base_frame} if into else set())
    if len(bases) > 1:
        listing = "; ".join(f"{s.path}: {s.roles.base}" for s in streams)
        msg = f"the demonstrations have different base frames ({listing}); choose one with `base`"
        raise RoleError(msg)
    base = bases.pop()
    if into is not None:
        frames = into.frames[1:]
        for s in streams:
            missing = [f for f in frames if f not in s.frames]
            if missing:
                msg = (
                    f"{s.path}: frames {', '.join(missing)} of the task are not in this recording; "
                    "name them with `frame` NAME=SOURCE"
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
        demo = segment_demonstration(s, path_text(path), thresholds, settings)
        demos.append(_only_frames(demo, frames))
    check_agreement(demos)
    parameters = _parameters(settings, thresholds)
    segments = build_segments(
        demos, [base, *frames], base, parameters, into.segments if into else ()
    )
    disagreeing = disagreements(segments, len(demos))
    if disagreeing:
        msg = (
            f"the {len(demos)} demonstrations agree on no frame in "
            f"{plural(len(disagreeing), 'segment')}: they may not be of the same task; record them again the same way, "
            "or pass `force` to learn them anyway"
        )
        if not force:
            raise DataError(msg, disagreeing)
        warn(
            msg.replace(", or pass `force` to learn them anyway", "")
            + ": "
            + "; ".join(disagreeing)
        )
    for line in never_separated_warnings(demos, segments):
        warn(line)
    return TaskModel(
        base_frame=base,
        frames=[base, *frames],
        parameters=parameters,
        demonstrations=demos,
        segments=segments,
        history=list(into.history) if into else [],
    )


def _refuse_duplicates(streams: Sequence[DemoStreams], into: TaskModel | None) -> None:
    """The same demonstration twice would count as two (every variance too small): the same
    file, or the same samples in another container (a converted copy)."""
    before = into.demonstrations if into else []
    files = {d.sha256: f"{d.source} (already in the task)" for d in before}
    samples = {
        d.recorded: (f"{d.source} (already in the task)", d.format) for d in before if d.recorded
    }
    twice = "a demonstration counted twice makes every variance smaller than it is; give each demonstration once"
    for s in streams:
        recorded = s.recorded
        if s.sha256 in files:
            msg = f"{s.path} is the same recording as {files[s.sha256]}: {twice}"
            raise UsageError(msg)
        if recorded in samples:
            msg = (
                f"{s.path} records the same demonstration as {samples[recorded][0]} (the same "
                f"end-effector, gripper and frame samples at the same times"
                f"{', in another container' if samples[recorded][1] != s.format_name else ''}): {twice}"
            )
            raise UsageError(msg)
        files[s.sha256] = str(s.path)
        samples[recorded] = (str(s.path), s.format_name)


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
            flag = f"`{name}`"
            msg = (
                f"{flag} {asked:g} differs from the {learned:g} the task was learned with; "
                "segments of its demonstrations would not match: learn anew to change it"
            )
            raise UsageError(msg)
    for name in ("closed_below", "open_above"):
        asked, learned = getattr(settings, name), getattr(p, name)
        if name in given and asked != learned:
            flag = f"`{name}`"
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
