"""Recordings on disk: one adapter per container format, chosen by content."""

from __future__ import annotations

import hashlib
from pathlib import Path

from ..errors import RecordingError, UsageError
from .base import Message, ReadReport, Recording, TopicStats
from .mcap import MAGIC as MCAP_MAGIC
from .mcap import McapRecording
from .rosbag1 import Rosbag1Recording
from .rosbag2 import SQLITE_MAGIC, RosbagsRecording, open_bag_directory

__all__ = [
    "Message",
    "ReadReport",
    "Recording",
    "TopicStats",
    "fingerprint",
    "open_recording",
]

_SUPPORTED = "an MCAP file, a ROS1 .bag, a rosbag2 directory or a .db3 file"


def open_recording(path: Path) -> Recording:
    """Open a recording of any supported format, recognised by its content.

    Raises:
        UsageError: ``path`` does not exist.
        RecordingError: ``path`` is not a recording lira can read.
    """
    if not path.exists():
        msg = f"{path}: no such file or directory; check the path"
        raise UsageError(msg)
    try:
        return _open(path)
    except OSError as err:
        msg = f"{path}: cannot be read ({err.strerror or err}); check its permissions"
        raise RecordingError(msg) from err


def _open(path: Path) -> Recording:
    if path.is_dir():
        return open_bag_directory(path)
    with path.open("rb") as stream:
        head = stream.read(16)
    if not head:
        msg = f"{path}: the file is empty; expected {_SUPPORTED}"
        raise RecordingError(msg)
    if head.startswith(MCAP_MAGIC):
        return McapRecording(path)
    if head.startswith(b"#ROSBAG V"):
        return Rosbag1Recording(path)
    if head.startswith(SQLITE_MAGIC):
        if path.suffix != ".db3":
            msg = (
                f"{path}: an SQLite file must end in .db3 to be read as rosbag2 storage; rename it"
            )
            raise RecordingError(msg)
        return RosbagsRecording(path)
    msg = f"{path}: not a recording lira can read; expected {_SUPPORTED}"
    raise RecordingError(msg)


def fingerprint(path: Path) -> str:
    """SHA-256 of a recording file, or of every file of a bag directory in name order."""
    digest = hashlib.sha256()
    files = [path] if path.is_file() else sorted(p for p in path.iterdir() if p.is_file())
    for file in files:
        with file.open("rb") as stream:
            while block := stream.read(1 << 20):
                digest.update(block)
    return digest.hexdigest()
