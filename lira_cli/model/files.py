"""Task, scene and plan files: read and validate, write atomically.

Every reader turns a bad file into one :class:`~lira_cli.errors.LiraError`
naming the file, with one detail line per invalid field.
"""

from __future__ import annotations

import errno
import json
import os
import stat
import sys
import tempfile
from collections.abc import Callable, Iterator, Sequence
from contextlib import AbstractContextManager, contextmanager, nullcontext
from pathlib import Path
from typing import Any, TypeVar

from pydantic import BaseModel, ValidationError

from .. import __version__
from ..errors import LiraError, ModelError, SceneError, UsageError, missing
from .task import SCHEMA_VERSION, Plan, SceneFile, TaskModel

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None  # type: ignore[assignment]

M = TypeVar("M", bound=BaseModel)


def path_text(path: Path | str) -> str:
    """A path as text a task file can hold: bytes that are not UTF-8 (a file name made
    elsewhere) are written as ``\\xff`` escapes instead of failing the JSON encoder."""
    return str(path).encode("utf-8", "surrogateescape").decode("utf-8", "backslashreplace")


def _field_path(loc: tuple[int | str, ...]) -> str:
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out or "(top level)"


def validation_lines(err: ValidationError) -> list[str]:
    """One line per field error: ``segments[0].candidates[1].status: Input should be ...``."""
    return [f"{_field_path(e['loc'])}: {e['msg']}" for e in err.errors()]


#: The path that means standard input (when read) or standard output (when written).
STREAM = Path("-")


def _read_json(path: Path, noun: str, error: type[LiraError]) -> Any:
    try:
        text = sys.stdin.read() if path == STREAM else path.read_text(encoding="utf-8")
        return json.loads(text)
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        msg = f"{path}: not a {noun}: not valid JSON ({err})"
        raise error(msg) from err
    except RecursionError:
        msg = f"{path}: not a {noun}: its JSON is nested too deeply to read"
        raise error(msg) from None
    except ValueError as err:  # an integer of thousands of digits
        msg = f"{path}: not a {noun}: {str(err).split(';')[0]}"
        raise error(msg) from None


#: What each kind of file lira writes is, as said to someone who gave the wrong one.
KINDS = {
    "lira task file": "a lira task (written by lira learn)",
    "plan": "a plan (written by lira query --plan)",
    "scene file": "a scene (schemas/scene.schema.json)",
}
#: Field errors shown under a message; the rest are counted.
MOST_DETAILS = 3


def kind_of(data: Any) -> str | None:
    """Which of :data:`KINDS` a JSON document looks like, by the fields only it has."""
    if not isinstance(data, dict):
        return None
    if "demonstrations" in data or "parameters" in data:
        return "lira task file"
    if "segments" in data and "scene" in data and "task" in data:
        return "plan"
    if "frames" in data and "segments" not in data:
        return "scene file"
    return None


def _validate(
    model: type[M], data: Any, path: Path, noun: str, error: type[LiraError], hint: str = ""
) -> M:
    try:
        return model.model_validate(data)
    except ValidationError as err:
        kind = kind_of(data)
        if kind is not None and kind != noun:
            msg = f"{path} is {KINDS[kind]}, not {KINDS[noun]}"
            raise error(msg) from err
        lines = validation_lines(err)
        msg = (
            f"{path}: not a valid {noun} ({len(lines)} error{'s' if len(lines) != 1 else ''}){hint}"
        )
        shown = lines[:MOST_DETAILS]
        if len(lines) > MOST_DETAILS:
            shown.append(f"... and {len(lines) - MOST_DETAILS} more")
        raise error(msg, shown) from err


def is_pipe(path: Path) -> bool:
    """A named pipe (``<(cat task.json)``): read once, as a stream."""
    try:
        return stat.S_ISFIFO(os.stat(path).st_mode)
    except OSError:
        return False


def load_model(path: Path) -> TaskModel:
    """Read and validate a task file.

    Raises:
        UsageError: The file does not exist.
        ModelError: Not JSON, a newer schema version, or invalid fields (listed one per line).
    """
    if path.is_dir():
        msg = f"{path} is a directory, not a task file"
        raise UsageError(msg)
    if path != STREAM and not path.is_file() and not is_pipe(path):
        msg = missing(path, "task file", f"create one with 'lira learn DEMO -o {path}'")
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
    replace_together([(path, _text_writer(text))])


def _text_writer(text: str) -> Callable[[Path], None]:
    def write(tmp: Path) -> None:
        with tmp.open("w", encoding="utf-8") as stream:
            stream.write(text)

    return write


def replace_atomically(path: Path, write: Callable[[Path], None]) -> None:
    """Have ``write`` fill a temporary file beside ``path``, then rename it over ``path``."""
    replace_together([(path, write)])


def _target(path: Path) -> Path:
    """Where ``path`` writes: through a symbolic link to the file it points to."""
    return Path(os.path.realpath(path)) if path.is_symlink() else path


def _temporary(path: Path) -> Path:
    directory = path.parent if str(path.parent) else Path()
    try:
        fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=directory)
    except OSError as err:
        msg = f"{path}: cannot be written ({err.strerror or err}); check that {directory} exists and is writable"
        raise UsageError(msg) from err
    os.close(fd)
    return Path(name)


def _finish_temporary(tmp: Path, path: Path) -> None:
    with tmp.open("rb") as stream:
        os.fsync(stream.fileno())
    if path.exists():
        os.chmod(tmp, path.stat().st_mode & 0o777)
    else:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)


def replace_together(outputs: Sequence[tuple[Path, Callable[[Path], None]]]) -> None:
    """Write every output to a temporary file beside it, and rename them all only when all succeeded.

    A symbolic link is written through to its target; ``-`` is standard
    output, written last. A failure (a full disk, SIGTERM, Ctrl-C) removes
    the temporary files and leaves every existing file as it was.

    Raises:
        UsageError: A folder cannot take a new file.
        ModelError: Writing failed; nothing was changed.
    """
    to_stdout = [write for path, write in outputs if Path(path) == STREAM]
    through = [(Path(path), write) for path, write in outputs if is_special(Path(path))]
    outputs = [
        (path, write)
        for path, write in outputs
        if Path(path) != STREAM and not is_special(Path(path))
    ]
    targets = [_target(Path(path)) for path, _ in outputs]
    temporaries: list[Path] = []
    try:
        for target, (_, write) in zip(targets, outputs, strict=True):
            temporaries.append(_temporary(target))
            write(temporaries[-1])
            _finish_temporary(temporaries[-1], target)
    except BaseException as err:
        for tmp in temporaries:
            tmp.unlink(missing_ok=True)
        if isinstance(err, OSError):
            where = targets[len(temporaries) - 1] if temporaries else targets[0]
            msg = f"{where}: cannot be written ({err.strerror or err}); nothing was changed"
            raise ModelError(msg) from err
        raise
    _rename_all(temporaries, targets)
    for path, write in through:
        _write_through(path, write)
    for write in to_stdout:
        _to_stdout(write)


def is_special(path: Path) -> bool:
    """``path`` is there but is no regular file (a named pipe, a device such as /dev/null).

    Such an output is written through, like standard output: never read first (a pipe
    would wait for a writer that never comes), never replaced by a rename.
    """
    if path == STREAM:
        return False
    try:
        mode = path.stat().st_mode
    except OSError:
        return False
    return not stat.S_ISREG(mode) and not stat.S_ISDIR(mode)


def _rename_all(temporaries: Sequence[Path], targets: Sequence[Path]) -> None:
    """Rename each temporary over its target; a failure removes every temporary left."""
    done: list[Path] = []
    for tmp, target in zip(temporaries, targets, strict=True):
        try:
            os.replace(tmp, target)
        except BaseException as err:
            for left in temporaries[len(done) :]:
                left.unlink(missing_ok=True)
            if not isinstance(err, OSError):
                raise
            why = err.strerror or str(err)
            if err.errno == errno.EXDEV:
                why += ": it is on another file system than its folder (a mount)"
            elif err.errno in (errno.EPERM, errno.EACCES):
                why += " (an immutable or protected file?)"
            changed = (
                f"{', '.join(str(p) for p in done)} {'was' if len(done) == 1 else 'were'} written"
                if done
                else "nothing was changed"
            )
            msg = f"{target}: cannot be replaced ({why}); {changed}"
            raise ModelError(msg) from err
        done.append(target)


def _write_through(path: Path, write: Callable[[Path], None]) -> None:
    """What ``write`` would put in a file, written into ``path`` as it is (a pipe, a device)."""
    with tempfile.TemporaryDirectory() as folder:
        tmp = Path(folder) / "out"
        write(tmp)
        data = tmp.read_bytes()
    try:
        with path.open("wb") as stream:
            stream.write(data)
    except OSError as err:
        msg = f"{path}: cannot be written ({err.strerror or err})"
        raise ModelError(msg) from err


def _to_stdout(write: Callable[[Path], None]) -> None:
    """What ``write`` would put in a file, on standard output."""
    with tempfile.TemporaryDirectory() as folder:
        tmp = Path(folder) / "out"
        write(tmp)
        data = tmp.read_bytes()
    if hasattr(sys.stdout, "buffer"):
        sys.stdout.buffer.write(data)
    else:  # a text stream (a test's)
        sys.stdout.write(data.decode())
    sys.stdout.flush()


def query_lock(task: Path, out: Path | None, *, dry_run: bool) -> AbstractContextManager[None]:
    """The lock a query holds while it runs: on the file it will write.

    That is the task, or the ``--out`` file instead (so that queries of one task,
    each with its own ``--out``, run side by side); nothing with ``--dry-run``,
    ``--out -`` or an output that is no regular file.
    """
    if dry_run or out == STREAM:
        return nullcontext()
    if out is None:
        return locked(
            task, fix="finish that one first, or give this one --out elsewhere or --dry-run"
        )
    if is_special(out):
        return nullcontext()
    return locked(
        out,
        doing="written",
        fix="finish that one first, or give this one another --out",
    )


@contextmanager
def locked(
    path: Path, doing: str = "queried", fix: str = "finish that one first"
) -> Iterator[None]:
    """Hold an advisory lock on ``path`` (a ``.NAME.lock`` file beside it) while the block runs.

    Raises:
        UsageError: Another lira holds it; the message names its process and ``fix``.
    """
    if fcntl is None:  # no advisory locks on Windows
        yield  # type: ignore[unreachable]
        return
    real = _target(path)
    lock = real.with_name(f".{real.name}.lock")
    while True:
        try:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as err:
            msg = f"{path}: cannot be locked ({err.strerror or err}); check that its folder is writable"
            raise UsageError(msg) from err
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            other = os.read(fd, 64).decode(errors="replace").strip() or "unknown"
            os.close(fd)
            msg = f"{path} is being {doing} by another lira (process {other}); {fix}"
            raise UsageError(msg) from None
        try:
            same = os.stat(lock).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)  # the lock file was replaced while we waited for it: take the new one
    os.ftruncate(fd, 0)
    os.write(fd, str(os.getpid()).encode())
    try:
        yield
    finally:
        lock.unlink(missing_ok=True)
        os.close(fd)


def save_model(model: TaskModel, path: Path) -> None:
    """Write a task model atomically, as indented JSON."""
    write_atomic(path, model_json(model))


def save_plan(plan: Plan, path: Path) -> None:
    """Write a plan atomically, as indented JSON."""
    write_atomic(path, model_json(plan))


def model_json(document: BaseModel) -> str:
    """A task or plan as the indented JSON lira writes."""
    return document.model_dump_json(indent=2) + "\n"


def save_together(documents: Sequence[tuple[BaseModel, Path]]) -> None:
    """Write tasks and plans all at once: all of them, or (on a failure) none."""
    replace_together([(path, _text_writer(model_json(doc))) for doc, path in documents])
