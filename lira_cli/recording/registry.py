"""Which adapter opens a recording, recognised by its content.

Adding a format is one adapter module (with a class or function that opens
it), its signature, and one line in :data:`FORMATS`. An adapter is imported
only when a recording of its format is opened: the container libraries cost
more to import than a small recording takes to read.
"""

from __future__ import annotations

import importlib
import stat
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import cast

from ..errors import RecordingError, UsageError, missing
from .base import Recording
from .signatures import MCAP_MAGIC, ROSBAG1_PREFIX, SQLITE_MAGIC

#: Bytes read from the start of a file to recognise its format.
HEAD_SIZE = 16


@dataclass(frozen=True)
class Format:
    """A container format lira reads.

    Attributes:
        name: What the user is told it expected.
        sniff: ``(path, first bytes)`` to whether this format's adapter reads
            it (the bytes are empty for a directory).
        opener: ``module:name`` of what opens the recording, in this package.
    """

    name: str
    sniff: Callable[[Path, bytes], bool]
    opener: str

    def open(self, path: Path) -> Recording:
        """Open ``path`` with this format's adapter (imported now)."""
        module, _, name = self.opener.partition(":")
        adapter = importlib.import_module(f".{module}", __package__)
        return cast("Callable[[Path], Recording]", getattr(adapter, name))(path)


def _starts_with(magic: bytes) -> Callable[[Path, bytes], bool]:
    def sniff(path: Path, head: bytes) -> bool:
        return head.startswith(magic)

    return sniff


def _is_directory(path: Path, head: bytes) -> bool:
    """A rosbag2 bag is a directory (with ``metadata.yaml``, or only its storage files)."""
    return path.is_dir()


#: Tried in order; the first whose sniff accepts the path opens it. A ROS1 bag of any
#: version goes to its adapter, which says that it reads 2.0.
FORMATS: tuple[Format, ...] = (
    Format("an MCAP file", _starts_with(MCAP_MAGIC), "mcap:McapRecording"),
    Format("a ROS1 .bag", _starts_with(ROSBAG1_PREFIX), "rosbag1:Rosbag1Recording"),
    Format("a rosbag2 directory", _is_directory, "rosbag2:open_bag_directory"),
    Format("a .db3 file", _starts_with(SQLITE_MAGIC), "rosbag2:open_db3"),
)


def _supported() -> str:
    names = [f.name for f in FORMATS]
    return ", ".join(names[:-1]) + " or " + names[-1]


def check_recording_path(path: Path) -> None:
    """A recording must be there, and be a file or directory (formats seek through their index).

    Raises:
        UsageError: ``path`` does not exist.
        RecordingError: ``path`` is a pipe.
    """
    if not path.exists():
        msg = missing(path, "file or directory", "check the path")
        raise UsageError(msg)
    if stat.S_ISFIFO(path.stat().st_mode):
        msg = (
            f"{path}: a pipe, not a file; a recording is read through its index, which needs "
            "a file: save the stream to a file first"
        )
        raise RecordingError(msg)


def open_recording(path: Path) -> Recording:
    """Open a recording of any supported format, recognised by its content.

    Raises:
        UsageError: ``path`` does not exist.
        RecordingError: ``path`` is not a recording lira can read.
    """
    check_recording_path(path)
    try:
        return _open(path)
    except OSError as err:
        msg = f"{path}: cannot be read ({err.strerror or err}); check its permissions"
        raise RecordingError(msg) from err


def _open(path: Path) -> Recording:
    head = b""
    if not path.is_dir():
        with path.open("rb") as stream:
            head = stream.read(HEAD_SIZE)
        if not head:
            msg = f"{path}: the file is empty; expected {_supported()}"
            raise RecordingError(msg)
    for fmt in FORMATS:
        if fmt.sniff(path, head):
            return fmt.open(path)
    msg = f"{path}: not a recording lira can read; expected {_supported()}"
    raise RecordingError(msg)
