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


def default_workers(count: int) -> int:
    """As many workers as files, at most one per core."""
    return max(1, min(count, os.cpu_count() or 1))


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
