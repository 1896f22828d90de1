"""Which adapter opens a recording, recognised by its content.

Adding a format is one adapter module (with a ``sniff`` and a class or
function that opens it) and one line in :data:`FORMATS`.
"""

from __future__ import annotations

import stat
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ..errors import RecordingError, UsageError, missing
from . import mcap, rosbag1, rosbag2
from .base import Recording

#: Bytes read from the start of a file to recognise its format.
HEAD_SIZE = 16


@dataclass(frozen=True)
class Format:
    """A container format lira reads.

    Attributes:
        name: What the user is told it expected.
        sniff: ``(path, first bytes)`` to whether this format's adapter reads
            it (the bytes are empty for a directory).
        open: Opens the recording.
    """

    name: str
    sniff: Callable[[Path, bytes], bool]
    open: Callable[[Path], Recording]


#: Tried in order; the first whose sniff accepts the path opens it.
FORMATS: tuple[Format, ...] = (
    Format("an MCAP file", mcap.sniff, mcap.McapRecording),
    Format("a ROS1 .bag", rosbag1.sniff, rosbag1.Rosbag1Recording),
    Format("a rosbag2 directory", rosbag2.is_bag_directory, rosbag2.open_bag_directory),
    Format("a .db3 file", rosbag2.is_sqlite, rosbag2.open_db3),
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
