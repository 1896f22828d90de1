"""Reading demonstrations in worker processes, started before the learning is imported."""

from __future__ import annotations

from collections.abc import Sequence
from functools import partial
from pathlib import Path

from ..demo.roles import RoleSpec
from ..demo.streams import DemoStreams, in_one_thread, load_streams
from ..errors import ProgressCallback, Warn
from ..parallel import ReadAhead


def _read_streams(
    path: Path, warn: Warn, progress: ProgressCallback | None, *, spec: RoleSpec, max_gap: float
) -> DemoStreams:
    return load_streams(path, spec, max_gap, progress, warn)


def start_reading(
    paths: Sequence[Path], spec: RoleSpec, max_gap: float, workers: int
) -> ReadAhead[DemoStreams]:
    """Start reading ``paths`` (as :func:`~lira_cli.demo.streams.load_streams`) in
    ``workers`` worker processes, each reading in one thread (this process uses the other
    core meanwhile)."""
    reader = partial(_read_streams, spec=spec, max_gap=max_gap)
    return ReadAhead(paths, reader, workers, setup=in_one_thread)
