"""Task, scene and plan files: read and validate, write atomically.

Every reader turns a bad file into one :class:`~lira_cli.errors.LiraError`
naming the file, with one detail line per invalid field.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

from pydantic import BaseModel, ValidationError

from .. import __version__
from ..errors import LiraError, ModelError, SceneError, UsageError
from .task import SCHEMA_VERSION, Plan, SceneFile, TaskModel

M = TypeVar("M", bound=BaseModel)


def _field_path(loc: tuple[int | str, ...]) -> str:
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out or "(top level)"


def validation_lines(err: ValidationError) -> list[str]:
    """One line per field error: ``segments[0].candidates[1].status: Input should be ...``."""
    return [f"{_field_path(e['loc'])}: {e['msg']}" for e in err.errors()]


def _read_json(path: Path, noun: str, error: type[LiraError]) -> Any:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        msg = f"{path}: not a {noun}: not valid JSON ({err})"
        raise error(msg) from err


def _validate(
    model: type[M], data: Any, path: Path, noun: str, error: type[LiraError], hint: str = ""
) -> M:
    try:
        return model.model_validate(data)
    except ValidationError as err:
        lines = validation_lines(err)
        msg = (
            f"{path}: not a valid {noun} ({len(lines)} error{'s' if len(lines) != 1 else ''}){hint}"
        )
        raise error(msg, lines) from err


def load_model(path: Path) -> TaskModel:
    """Read and validate a task file.

    Raises:
        UsageError: The file does not exist.
        ModelError: Not JSON, a newer schema version, or invalid fields (listed one per line).
    """
    if path.is_dir():
        msg = f"{path} is a directory, not a task file"
        raise UsageError(msg)
    if not path.is_file():
        msg = f"{path}: no such task file; create one with 'lira learn DEMO -o {path}'"
        raise UsageError(msg)
    data = _read_json(path, "lira task file", ModelError)
    if not isinstance(data, dict):
        msg = f"{path}: not a lira task file: expected a JSON object"
        raise ModelError(msg)
    version = data.get("schema_version")
    if isinstance(version, int) and version > SCHEMA_VERSION:
        msg = (
            f"{path}: written by a newer lira (schema_version {version}); this lira {__version__} "
            f"reads schema_version {SCHEMA_VERSION}: upgrade lira"
        )
        raise ModelError(msg)
    return _validate(TaskModel, data, path, "lira task file", ModelError)


def load_scene_file(path: Path) -> SceneFile:
    """Read and validate a JSON scene file (``schemas/scene.schema.json``).

    Raises:
        SceneError: Not JSON, or invalid fields (listed one per line).
    """
    data = _read_json(path, "scene file", SceneError)
    return _validate(
        SceneFile, data, path, "scene file", SceneError, "; see schemas/scene.schema.json"
    )


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and a rename.

    A reader never sees a half-written file, and a failure leaves any
    existing file untouched.
    """

    def write(tmp: Path) -> None:
        with tmp.open("w", encoding="utf-8") as stream:
            stream.write(text)

    replace_atomically(path, write)


def replace_atomically(path: Path, write: Callable[[Path], None]) -> None:
    """Have ``write`` fill a temporary file beside ``path``, then rename it over ``path``.

    Raises:
        UsageError: The folder cannot take a new file.
        ModelError: Writing failed; any existing file is untouched.
    """
    path = Path(path)
    directory = path.parent if str(path.parent) else Path()
    try:
        fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=directory)
    except OSError as err:
        msg = f"{path}: cannot be written ({err.strerror or err}); check that {directory} exists and is writable"
        raise UsageError(msg) from err
    os.close(fd)
    tmp = Path(name)
    try:
        write(tmp)
        with tmp.open("rb") as stream:
            os.fsync(stream.fileno())
        if path.exists():
            os.chmod(tmp, path.stat().st_mode & 0o777)
        else:
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException as err:
        tmp.unlink(missing_ok=True)
        if isinstance(err, OSError):
            msg = f"{path}: cannot be written ({err.strerror or err}); nothing was changed"
            raise ModelError(msg) from err
        raise


def save_model(model: TaskModel, path: Path) -> None:
    """Write a task model atomically, as indented JSON."""
    write_atomic(path, model.model_dump_json(indent=2) + "\n")


def save_plan(plan: Plan, path: Path) -> None:
    """Write a plan atomically, as indented JSON."""
    write_atomic(path, plan.model_dump_json(indent=2) + "\n")
