"""One streaming pass over a recording that keeps what lira can use, as arrays.

Only topics of types lira understands (poses, TF, joint states, gripper
widths) are decoded; everything else (camera images, point clouds) is never
read into memory. The result, an :class:`Inventory`, is what role discovery
and demonstration extraction work on.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ProgressCallback, RecordingError, plural
from ..extract import Kind, TfAccumulator, collect, kind_of
from ..geometry.tf import TfEdge, TfTree
from ..geometry.tracks import PoseTrack
from ..geometry.transforms import FloatArray, normalize_quaternions
from ..recording import ReadReport, TopicStats, open_recording

#: Names of scalar topics that may carry a gripper width or a closed flag.
GRIPPER_HINT = re.compile(r"gripper|grasp|finger|width|hand", re.IGNORECASE)
#: Tolerance on quaternion norms before lira warns that it normalised them.
QUATERNION_NORM_TOLERANCE = 1e-3


@dataclass
class PoseSeries:
    """The poses of one topic, cleaned (sorted, finite, unit quaternions).

    Attributes:
        topic: Topic name.
        msgtype: Message type (``pkg/Name``).
        frame_id: Frame the poses are expressed in ('' when the messages do not say).
        child_frame_id: Frame the poses describe, when the message names it.
        track: The samples.
    """

    topic: str
    msgtype: str
    frame_id: str
    child_frame_id: str
    track: PoseTrack


@dataclass
class GripperSeries:
    """Gripper samples of one topic: a width (m) or a closed flag."""

    topic: str
    msgtype: str
    times: FloatArray
    values: FloatArray
    binary: bool
    joints: tuple[str, ...] = ()


@dataclass
class Inventory:
    """Everything usable in one recording.

    Attributes:
        path: The recording as given.
        format_name: Container format.
        topics: Every topic with index statistics.
        tf: The TF tree from ``/tf`` and ``/tf_static``.
        poses: Pose topics by name.
        grippers: Joint-state (with finger joints) and scalar topics by name.
        joint_names: Joint names seen on each JointState topic.
        report: Damage, undecodable messages and skipped topics.
        warnings: Cleaning notes (NaN samples dropped, quaternions normalised).
        container: What the container says of itself (compression, chunks, storage id).
    """

    path: Path
    format_name: str
    topics: list[TopicStats]
    tf: TfTree
    poses: dict[str, PoseSeries]
    grippers: dict[str, GripperSeries]
    joint_names: dict[str, list[str]]
    report: ReadReport
    warnings: list[str] = field(default_factory=list)
    container: dict[str, str] = field(default_factory=dict)

    def msgtype(self, topic: str) -> str | None:
        """The (first) type of ``topic``, None when the recording has no such topic."""
        for stats in self.topics:
            if stats.topic == topic:
                return stats.msgtypes[0] if stats.msgtypes else None
        return None

    def find_topic(self, name: str) -> str | None:
        """The recorded spelling of ``name``, with or without a leading slash."""
        names = {t.topic for t in self.topics}
        for candidate in (name, "/" + name.lstrip("/"), name.lstrip("/")):
            if candidate in names:
                return candidate
        return None

    def reading_warnings(self) -> list[str]:
        """What went wrong or was fixed while reading, one sentence each, naming the file."""
        report, path = self.report, self.path
        warnings = list(self.warnings)
        if report.damage:
            span = ""
            if report.first_good is not None and report.last_good is not None:
                origin = self.span[0] if self.span else report.first_good
                span = (
                    f"; recovered {report.first_good - origin:.2f} s to "
                    f"{report.last_good - origin:.2f} s ({report.last_good - report.first_good:.2f} s)"
                )
            warnings.append(
                f"{path}: the recording is damaged ({report.damage}); read up to the damage{span}"
            )
        warnings.extend(
            f"{path}: {plural(count, 'message')} of {topic} could not be decoded and "
            f"{'was' if count == 1 else 'were'} skipped"
            for topic, count in report.undecodable.items()
        )
        warnings.extend(
            f"{path}: topic {topic} skipped: {reason}" for topic, reason in report.skipped.items()
        )
        warnings.extend(f"{path}: topic {topic}: {note}" for topic, note in report.notes.items())
        warnings.extend(f"{path}: {remark}" for remark in report.remarks)
        return warnings

    @property
    def span(self) -> tuple[float, float] | None:
        """First and last message time over all topics, when the index knows."""
        firsts = [t.first for t in self.topics if t.first is not None]
        lasts = [t.last for t in self.topics if t.last is not None]
        return (min(firsts), max(lasts)) if firsts and lasts else None


def default_selection(stats: TopicStats) -> bool:
    """Topics decoded when no flag narrows the choice: TF, poses, joint states, hinted scalars."""
    kind = kind_of(stats)
    if kind in ("width", "bool"):
        return bool(GRIPPER_HINT.search(stats.topic))
    return kind is not None


def topic_kinds(
    topics: list[TopicStats], select: Callable[[TopicStats], bool] = default_selection
) -> dict[str, Kind]:
    """The kind of data of every decodable topic ``select`` accepts."""
    return {
        t.topic: kind
        for t in topics
        if t.problem is None and (kind := kind_of(t)) is not None and select(t)
    }


def take_inventory(
    path: Path,
    select: Callable[[TopicStats], bool] = default_selection,
    progress: ProgressCallback | None = None,
    *,
    columnar: bool = True,
) -> Inventory:
    """Read a recording once and keep the topics ``select`` accepts, as arrays.

    ``columnar=False`` decodes every message one by one instead of reading
    blocks as columns (the same arrays, slower; the tests compare the two).

    Raises:
        UsageError: The path does not exist.
        RecordingError: Not a recording, or damaged with nothing usable left.
    """
    recording = open_recording(path)
    try:
        topics = recording.topics()
        kinds = topic_kinds(topics, select)
        chosen = [t for t in topics if t.topic in kinds]
        total = (
            sum(t.count or 0 for t in chosen) if all(t.count is not None for t in chosen) else None
        )
        collected = collect(
            recording,
            kinds,
            None if progress is None else lambda done: progress(done, total),
            columnar=columnar,
        )
        report = recording.report
        format_name = recording.format_name
        container = recording.container()
    finally:
        recording.close()

    if report.damage and report.last_good is None:
        msg = f"{path}: the recording is damaged and nothing usable could be read ({report.damage})"
        raise RecordingError(msg)
    warnings: list[str] = []
    inventory = Inventory(
        path=path,
        format_name=format_name,
        topics=topics,
        tf=_tf_tree(collected.tf, warnings, path),
        poses={},
        grippers={},
        joint_names={topic: acc.names_seen for topic, acc in collected.joints.items()},
        report=report,
        warnings=warnings,
        container=container,
    )
    for topic, acc in collected.poses.items():
        times, positions, quats = acc.arrays()
        track = clean_pose_samples(times, positions, quats, f"{path}: topic {topic}", warnings)
        if track is not None:
            frame_ids = sorted(acc.frame_ids)
            inventory.poses[topic] = PoseSeries(
                topic,
                acc.msgtype,
                frame_ids[0].lstrip("/") if frame_ids else "",
                acc.child_frame_id,
                track,
            )
    for topic, jacc in collected.joints.items():
        if jacc.fingers:
            times, widths = jacc.arrays()
            times, widths = _clean_scalar(times, widths, f"{path}: topic {topic}", warnings)
            inventory.grippers[topic] = GripperSeries(
                topic,
                inventory.msgtype(topic) or "",
                times,
                widths,
                binary=False,
                joints=jacc.fingers,
            )
    for topic, sacc in collected.scalars.items():
        times, values = sacc.arrays()
        times, values = _clean_scalar(times, values, f"{path}: topic {topic}", warnings)
        inventory.grippers[topic] = GripperSeries(
            topic, inventory.msgtype(topic) or "", times, values, binary=sacc.binary
        )
    return inventory


def clean_pose_samples(
    times: FloatArray, positions: FloatArray, quats: FloatArray, what: str, warnings: list[str]
) -> PoseTrack | None:
    """Sort by time, drop non-finite samples, normalise quaternions; warn about each."""
    finite = (
        np.isfinite(times) & np.isfinite(positions).all(axis=1) & np.isfinite(quats).all(axis=1)
    )
    with np.errstate(all="ignore"):  # absurd values (a corrupt message) overflow: they are dropped
        norms = np.linalg.norm(np.where(np.isfinite(quats), quats, 0.0), axis=1)
    finite &= np.isfinite(norms) & (norms > 1e-6)
    dropped = int((~finite).sum())
    if dropped:
        warnings.append(
            f"{what}: dropped {dropped} of {len(times)} samples with NaN, infinite or zero values"
        )
    times, positions, quats = times[finite], positions[finite], quats[finite]
    if len(times) == 0:
        return None
    unit, norms = normalize_quaternions(quats)
    off = np.abs(norms - 1.0) > QUATERNION_NORM_TOLERANCE
    if off.any():
        warnings.append(
            f"{what}: normalised {int(off.sum())} quaternions whose norm was not 1 "
            f"(between {norms.min():.3g} and {norms.max():.3g})"
        )
    order = np.argsort(times, kind="stable")
    times, positions, unit = times[order], positions[order], unit[order]
    # Repeated stamps: keep the last sample of each.
    keep = np.append(times[1:] != times[:-1], True)
    return PoseTrack(times[keep], positions[keep], unit[keep])


def _clean_scalar(
    times: FloatArray, values: FloatArray, what: str, warnings: list[str]
) -> tuple[FloatArray, FloatArray]:
    finite = np.isfinite(times) & np.isfinite(values)
    dropped = int((~finite).sum())
    if dropped:
        warnings.append(
            f"{what}: dropped {dropped} of {len(times)} samples with NaN or infinite values"
        )
    times, values = times[finite], values[finite]
    order = np.argsort(times, kind="stable")
    return times[order], values[order]


def _tf_tree(acc: TfAccumulator, warnings: list[str], path: Path) -> TfTree:
    by_child: dict[str, list[tuple[str, int]]] = {}
    for (parent, child), samples in acc.edges.items():
        by_child.setdefault(child, []).append((parent, len(samples)))
    tree = TfTree()
    for child, parents in by_child.items():
        parents.sort(key=lambda p: -p[1])
        parent = parents[0][0]
        if len(parents) > 1:
            others = ", ".join(repr(p) for p, _ in parents[1:])
            warnings.append(
                f"{path}: TF frame {child!r} has several parents; using {parent!r} (also seen: {others})"
            )
        samples = acc.edges[(parent, child)]
        times, positions, quats = samples.arrays()
        track = clean_pose_samples(
            times, positions, quats, f"{path}: TF edge {parent} -> {child}", warnings
        )
        if track is None:
            continue
        if samples.static:
            # A static transform holds at every time; the latest one published wins.
            track = PoseTrack.constant(track.positions[-1], track.quaternions[-1])
        tree.edges[child] = TfEdge(parent, child, track, len(samples))
    return tree
