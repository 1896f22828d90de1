"""SHA-256 of recordings: which files a task was learned from.

Hashing reads every byte of a recording, as much CPU as reading what learn
needs from it, so :class:`Fingerprints` hashes in a background thread (hashlib
releases the GIL) while the command is still importing and starting up.
"""

from __future__ import annotations

import hashlib
import threading
from collections.abc import Sequence
from pathlib import Path


def fingerprint(path: Path) -> str:
    """SHA-256 of a recording file, or of every file of a bag directory in name order."""
    digest = hashlib.sha256()
    files = [path] if path.is_file() else sorted(p for p in path.iterdir() if p.is_file())
    for file in files:
        with file.open("rb") as stream:
            while block := stream.read(1 << 20):
                digest.update(block)
    return digest.hexdigest()


class Fingerprints:
    """The fingerprints of ``paths``, computed one after the other in a background thread.

    Calling it with a path gives that path's fingerprint, waiting for it if
    needed; a path that could not be hashed in the background is hashed again
    in the caller, so its error is raised where it is asked for.
    """

    def __init__(self, paths: Sequence[Path]) -> None:
        self._done: dict[Path, str] = {}
        self._thread = threading.Thread(target=self._run, args=(list(paths),), daemon=True)
        self._thread.start()

    def _run(self, paths: list[Path]) -> None:
        for path in paths:
            try:
                self._done[path] = fingerprint(path)
            except OSError:
                continue

    def wait(self) -> None:
        """Wait until every path has been hashed (before forking worker processes)."""
        self._thread.join()

    def __call__(self, path: Path) -> str:
        self.wait()
        return self._done.get(path) or fingerprint(path)
