"""A seeded simulator of pick-and-place demonstrations, for the sample data and the tests."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Literal

from .. import writing
from ..writing import Container, TypeRegistry
from .conventions import Msg
from .franka_msgs import ROS1_TYPES, ROS2_TYPES

__all__ = ["Container", "registry", "write_recording"]


def registry(ros_version: Literal[1, 2]) -> TypeRegistry:
    """Standard types plus the franka_msgs (and, for ROS1, tf2_msgs) definitions."""
    return TypeRegistry(ros_version, ROS1_TYPES if ros_version == 1 else ROS2_TYPES)


def write_recording(path: Path, messages: Sequence[Msg], container: Container) -> None:
    """Write simulated messages with the real writers (see :func:`lira_cli.writing.write_recording`)."""
    writing.write_recording(path, messages, container, registry)
