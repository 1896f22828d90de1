"""Reading several recordings at once, in worker processes, with the same result as one by one.

Each recording is read in its own process (they share nothing); the results
and the warnings come back in the order of the paths, so ``workers`` changes
how long a run takes and nothing else.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from functools import partial
from pathlib import Path
from typing import TypeVar

from .errors import Warn

T = TypeVar("T")


#: Below this many bytes of recordings in all, worker processes cost more than they save:
#: each one starts Python and imports numpy, scipy and the readers again (about 0.3 s),
#: while lira reads well over 100 MB/s in one process.
WORKER_BYTES = 64 * 1024 * 1024


def size_on_disk(path: Path) -> int:
    """Bytes of a recording: its file, or the files of a bag directory (0 if unreadable)."""
    try:
        if path.is_dir():
            return sum(p.stat().st_size for p in path.iterdir() if p.is_file())
        return path.stat().st_size
    except OSError:
        return 0


def default_workers(paths: Sequence[Path]) -> int:
    """One worker per file, at most one per core, and none (1) where the files are too small
    for worker processes to pay off (:data:`WORKER_BYTES`)."""
    if len(paths) < 2 or sum(size_on_disk(p) for p in paths) < WORKER_BYTES:
        return 1
    return max(1, min(len(paths), os.cpu_count() or 1))


def _collecting(read: Callable[[Path, Warn], T], path: Path) -> tuple[T, list[str]]:
    warnings: list[str] = []
    return read(path, warnings.append), warnings


def read_each(
    paths: Sequence[Path], read: Callable[[Path, Warn], T], workers: int, warn: Warn
) -> list[T]:
    """``read(path, warn)`` for every path, in ``workers`` processes (1: in this one).

    ``read`` must be a module-level function (or a partial of one) so it can
    be sent to a worker; its warnings are said here, in the order of the paths.

    Raises:
        LiraError: The first path (in order) whose reading failed.
    """
    if workers <= 1 or len(paths) < 2:
        return [read(path, warn) for path in paths]
    # fork: the workers start with everything imported, and nothing is pickled but the results.
    context = multiprocessing.get_context("fork")
    results: list[T] = []
    with ProcessPoolExecutor(max_workers=min(workers, len(paths)), mp_context=context) as pool:
        for result, warnings in pool.map(partial(_collecting, read), paths):
            for message in warnings:
                warn(message)
            results.append(result)
    return results
