"""Reading recordings in worker processes, with the same result as one by one here.

Each recording is read in its own process (they share nothing); the results,
the warnings and the progress come back in the order of the paths, so
``workers`` changes how long a run takes and nothing else. A command starts
the workers (:class:`ReadAhead`) before it imports what it needs after the
reading (pydantic, the task model, the learning), so both run at once.
"""

from __future__ import annotations

import multiprocessing
import os
import queue
import signal
import sys
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from functools import partial
from pathlib import Path
from typing import Any, Generic, TypeVar

from .errors import ProgressCallback, Warn
from .fingerprint import size_on_disk

T = TypeVar("T")


#: Below this many bytes of recordings in all, worker processes cost more than they save:
#: a forked worker starts at once with everything imported, but its result comes back
#: pickled, while lira reads a small recording in a few tens of milliseconds.
WORKER_BYTES = 16 * 1024 * 1024


def default_workers(paths: Sequence[Path]) -> int:
    """Worker processes to read ``paths`` in: one per file, at most one per core, and none
    (0: in this process) where the files are too small for them to pay off
    (:data:`WORKER_BYTES`). One large recording gets a worker of its own: it reads while
    this process imports what comes after the reading."""
    if not paths or sum(size_on_disk(p) for p in paths) < WORKER_BYTES:
        return 0
    return max(1, min(len(paths), os.cpu_count() or 1))


#: ``(index of the path, messages read, of how many)`` from the workers; set before they
#: are forked, so that they inherit it.
_PROGRESS: Any = None
#: Seconds between two progress reports of a worker.
_PROGRESS_EVERY = 0.1
#: Seconds the parent waits for a report before it looks at the results again.
_POLL = 0.02


#: prctl's option that signals a process when the thread that forked it ends (Linux).
_PR_SET_PDEATHSIG = 1


def _die_with_parent(parent: int, lifeline: tuple[int, ...]) -> None:
    """A worker's first act: end when the process that forked it is gone, whatever killed
    it (a worker blocked writing its result, or waiting for work, would otherwise live on,
    holding the caller's stdout and stderr open).

    On Linux the kernel sends SIGKILL when the parent dies; everywhere, a thread reads the
    lifeline pipe, whose write end only the parent holds: it ends at its close. A worker
    leaves SIGTERM and Ctrl-C to the parent, which stops the workers itself.
    """
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    read_end, write_end = lifeline
    os.close(write_end)
    if sys.platform == "linux":
        import ctypes  # noqa: PLC0415 - only in a worker, after the fork

        ctypes.CDLL(None).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    if os.getppid() != parent:  # gone before the signal was asked for
        os._exit(1)
    threading.Thread(target=_end_at_eof, args=(read_end,), daemon=True).start()


def _start_worker(parent: int, lifeline: tuple[int, ...], setup: Callable[[], object]) -> None:
    _die_with_parent(parent, lifeline)
    setup()


def _end_at_eof(fd: int) -> None:
    while os.read(fd, 1):
        pass
    os._exit(1)


def _collecting(read: Reader[T], index: int, path: Path) -> tuple[T, list[str]]:
    warnings: list[str] = []
    reports = _PROGRESS
    if reports is None:
        return read(path, warnings.append, None), warnings
    reports.cancel_join_thread()  # a worker never waits at its exit for the parent to listen
    last = 0.0

    def report(done: int, total: int | None) -> None:
        nonlocal last
        if time.monotonic() - last >= _PROGRESS_EVERY:
            last = time.monotonic()
            reports.put((index, done, total))

    result = read(path, warnings.append, report)
    reports.put((index, None, None))  # done: the parent stops waiting for progress at once
    return result, warnings


#: ``read(path, warn, progress)``: one recording; ``progress(done, total)`` may be None.
Reader = Callable[[Path, Warn, ProgressCallback | None], T]


class ReadAhead(Generic[T]):
    """Recordings read in ``workers`` worker processes started now, while this one goes on.

    ``read`` must be a module-level function (or a partial of one) so it can be
    sent to a worker, as must ``setup``, which each worker runs once before it reads.
    The results, the warnings and the first failure come back from :meth:`results` in
    the order of the paths, exactly as one by one here.
    """

    def __init__(
        self,
        paths: Sequence[Path],
        read: Reader[T],
        workers: int,
        setup: Callable[[], object] = lambda: None,
    ) -> None:
        global _PROGRESS  # noqa: PLW0603 - inherited by the workers forked below
        self.paths = list(paths)
        # fork: the workers start with everything imported so far, and nothing is pickled
        # but the calls and the results.
        context = multiprocessing.get_context("fork")
        self._progress = _PROGRESS = context.Queue()
        self._lifeline: tuple[int, ...] = os.pipe()
        self._pool = ProcessPoolExecutor(
            max_workers=max(1, min(workers, len(self.paths))),
            mp_context=context,
            initializer=_start_worker,
            initargs=(os.getpid(), self._lifeline, setup),
        )
        self._futures = [
            self._pool.submit(_collecting, read, index, path)
            for index, path in enumerate(self.paths)
        ]
        _PROGRESS = None

    def results(
        self,
        warn: Warn,
        progress: Callable[[Path], ProgressCallback | None] = lambda _: None,
        meanwhile: Callable[[], object] = lambda: None,
    ) -> list[T]:
        """Every result in the order of the paths, their warnings said through ``warn``;
        ``meanwhile()`` is done here first, while the workers read.

        Raises:
            LiraError: The first path (in order) whose reading failed.
        """
        shown: dict[int, ProgressCallback | None] = {}
        try:
            meanwhile()
            results = []
            for future in self._futures:
                while not future.done():
                    self._show(progress, shown)
                result, warnings = future.result()
                for message in warnings:
                    warn(message)
                results.append(result)
            return results
        finally:
            self.close()

    def _show(
        self,
        progress: Callable[[Path], ProgressCallback | None],
        shown: dict[int, ProgressCallback | None],
    ) -> None:
        try:
            index, done, total = self._progress.get(timeout=_POLL)
        except queue.Empty:
            return
        if done is None:
            return
        if index not in shown:
            shown[index] = progress(self.paths[index])
        if (callback := shown[index]) is not None:
            callback(done, total)

    def close(self) -> None:
        """Stop the workers (those still reading finish first)."""
        self._pool.shutdown(wait=True, cancel_futures=True)
        for fd in self._lifeline:
            os.close(fd)
        self._lifeline = ()


def _without_progress(read: Callable[[Path, Warn], T], path: Path, warn: Warn, _: object) -> T:
    return read(path, warn)


def read_each(
    paths: Sequence[Path], read: Callable[[Path, Warn], T], workers: int, warn: Warn
) -> list[T]:
    """``read(path, warn)`` for every path, in ``workers`` processes (0 or 1: in this one).

    ``read`` must be a module-level function (or a partial of one) so it can be
    sent to a worker; its warnings are said here, in the order of the paths.

    Raises:
        LiraError: The first path (in order) whose reading failed.
    """
    if workers <= 1 or len(paths) < 2:
        return [read(path, warn) for path in paths]
    return ReadAhead(paths, partial(_without_progress, read), workers).results(warn)
