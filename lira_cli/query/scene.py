"""A new scene: where every frame is, in the base frame, read from a JSON file or a recording."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..demo.inventory import take_inventory
from ..demo.roles import RoleSpec, Source, resolve_base, resolve_ee, resolve_frames
from ..demo.streams import frame_track
from ..errors import LiraError, RoleError, SceneError, UsageError, missing
from ..geometry.transforms import FloatArray, normalize_quaternions, transforms_from_pq
from ..model import TaskModel, load_scene_file
from ..model.files import is_pipe, path_text
from ..model.task import FARTHEST


@dataclass
class Scene:
    """Frame poses of one scene.

    Attributes:
        source: The file as given.
        base_frame: Frame the poses are in.
        frames: Frame name to its ``(4, 4)`` pose in the base frame.
        notes: What the reader had to fix or leave out, for warnings.
    """

    source: str
    base_frame: str
    frames: dict[str, FloatArray]
    notes: list[str] = field(default_factory=list)


def is_scene_file(path: Path) -> bool:
    """A JSON scene file (rather than a recording); a pipe can only be one (a recording needs seeking)."""
    if is_pipe(path):
        return True
    if not path.is_file():
        return False
    if path.suffix.lower() == ".json":
        return True
    with path.open("rb") as stream:
        return stream.read(64).lstrip().startswith(b"{")


def load_scene(path: Path, spec: RoleSpec, at: float | None = None, max_gap: float = 0.5) -> Scene:
    """Read a scene from a JSON scene file or a recording.

    Raises:
        UsageError: The path does not exist.
        SceneError, RecordingError, RoleError, DataError: The scene cannot be used.
    """
    if not path.exists():
        msg = missing(path, "scene file or recording", "check the path")
        raise UsageError(msg)
    if is_scene_file(path):
        if at is not None:
            msg = "`at` applies to a recording, not to a JSON scene file"
            raise UsageError(msg)
        return scene_from_json(path)
    return scene_from_recording(path, spec, at, max_gap)


def scene_from_json(path: Path) -> Scene:
    """Read and validate a JSON scene file (``schemas/scene.schema.json``)."""
    scene = load_scene_file(path)
    notes: list[str] = []
    frames: dict[str, FloatArray] = {}
    # The model has rejected NaN, infinity and zero quaternions already.
    for name, pose in scene.frames.items():
        unit, norms = normalize_quaternions(np.array(pose.orientation, dtype=np.float64))
        if abs(norms[0] - 1.0) > 1e-3:
            notes.append(f"{path}: frame {name!r}: normalised its quaternion (norm {norms[0]:.4g})")
        frames[name] = transforms_from_pq(np.array(pose.position, dtype=np.float64), unit)[0]
    return Scene(path_text(path), scene.base_frame, frames, notes)


def scene_from_recording(path: Path, spec: RoleSpec, at: float | None, max_gap: float) -> Scene:
    """Frame poses from a recording: each frame's last pose, or its pose ``at`` seconds in."""
    inventory = take_inventory(path)
    notes = list(inventory.warnings)
    try:
        ee: Source | None = resolve_ee(inventory, spec)
    except RoleError:
        if not spec.base:
            raise
        ee = None  # a scene needs no end-effector once the base is named
    base = resolve_base(inventory, spec, ee) if ee is not None else (spec.base or "").lstrip("/")
    placeholder = ee or Source("tf", base)
    sources, _, skipped = resolve_frames(inventory, spec, placeholder, base)
    notes.extend(
        f"{path}: frame {name!r} is not used: {reason}" for name, reason in skipped.items()
    )
    span = inventory.span
    origin = span[0] if span else 0.0
    if at is not None and span is not None and not 0.0 <= at <= span[1] - span[0]:
        msg = f"{path}: `at` {at:g} s is outside the recording (0 to {span[1] - span[0]:.2f} s)"
        raise UsageError(msg)
    frames: dict[str, FloatArray] = {}
    for name, source in sources.items():
        track = frame_track(inventory, base, source, f"{path}: frame {name!r} ({source})", origin)
        if at is not None:
            time = origin + at
        elif track.sample_times is not None and len(track.sample_times):
            time = float(track.sample_times[-1])
        else:
            time = span[1] if span else 0.0
        try:
            frames[name] = track.transforms(np.array([time]), max_gap)[0]
        except LiraError as err:
            if spec.frames:
                raise
            notes.append(f"{err.message}; it is not in the scene")
    return Scene(path_text(path), base, frames, notes)


def check_scene(
    scene: Scene, model: TaskModel
) -> tuple[dict[str, FloatArray], list[str], list[str]]:
    """The scene's poses of the task's frames, with warnings and plain notes about the rest.

    Returns:
        ``(frame2base, warnings, remarks)``: the task frames present in the
        scene; warnings for the teacher (missing frames, an ignored base
        pose); remarks (scene frames the task does not know).

    Raises:
        SceneError: The scene is in another base frame or names none of the task's frames.
    """
    if scene.base_frame != model.base_frame:
        msg = (
            f"{scene.source}: the scene is in {scene.base_frame!r} but the task is in "
            f"{model.base_frame!r}; give the poses in {model.base_frame}"
        )
        raise SceneError(msg)
    for name, pose in scene.frames.items():
        distance = float(np.abs(pose[:3, 3]).max()) if np.isfinite(pose).all() else np.inf
        if distance > FARTHEST:
            msg = (
                f"{scene.source}: frame {name!r} is {distance:.3g} m from the base, beyond the "
                f"{FARTHEST:.0f} m any robot reaches; check the scene's units and values"
            )
            raise SceneError(msg)
    warnings: list[str] = []
    remarks: list[str] = []
    known = [f for f in model.frames[1:] if f in scene.frames]
    unknown = sorted(f for f in scene.frames if f not in model.frames)
    if model.base_frame in scene.frames and not np.allclose(
        scene.frames[model.base_frame], np.eye(4), atol=1e-6
    ):
        warnings.append(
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
        warnings.append(
            f"{scene.source}: frames {', '.join(missing)} are not in the scene; candidates "
            "that depend on them are not used here (they stay valid in the task)"
        )
    if unknown:
        remarks.append(
            f"{scene.source}: scene frames {', '.join(unknown)} are not in the task; ignored"
        )
    return {f: scene.frames[f] for f in known}, warnings, remarks
