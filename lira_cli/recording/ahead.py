"""Reading the next chunks in a helper thread while this one decodes the last.

Reading a file and inflating lz4, zstd or bz2 release the GIL, so one helper
thread that reads and decompresses chunk ``k + 1`` while the caller locates
and decodes the messages of chunk ``k`` uses the second core. The results
come in the order of the jobs, and a job's error is raised where its result
would have been, after every earlier result: damage is reported exactly as
when one thread does everything.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from typing import TypeVar

T = TypeVar("T")

#: Chunks read ahead of the one being decoded (0: everything in the calling thread).
#: Each is one decompressed chunk in memory, a few megabytes at most.
READ_AHEAD = 2


def in_one_thread() -> None:
    """Read in the calling thread from now on, with no helper: for a worker process, whose
    parent uses the other core meanwhile (hashing, importing), where a helper thread only
    takes turns with the decoding (measured: the read of one large recording in a worker
    is as fast or faster without it)."""
    global READ_AHEAD  # noqa: PLW0603 - set once, in a worker process
    READ_AHEAD = 0


def read_ahead(jobs: Iterable[Callable[[], T]], depth: int | None = None) -> Iterator[T]:
    """``job()`` of every job in order, up to ``depth`` of them (default :data:`READ_AHEAD`)
    running ahead in one helper thread.

    The jobs must not share state with the caller's work between results (each
    reads its own bytes, with ``os.pread``). Stopping early cancels the jobs not
    yet started and waits for the one running.
    """
    depth = READ_AHEAD if depth is None else depth
    if depth <= 0:
        for job in jobs:
            yield job()
        return
    pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="lira-read")
    pending: deque[Future[T]] = deque()
    try:
        for job in jobs:
            pending.append(pool.submit(job))
            if len(pending) > depth:
                yield pending.popleft().result()
        while pending:
            yield pending.popleft().result()
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
