"""SHA-256 of recordings: which files a task was learned from.

Hashing reads every byte of a recording, as much CPU as reading what learn
needs from it, so :class:`Fingerprints` hashes in a helper process while the
command is still importing and starting up (``python -m lira_cli.fingerprint
PATH...`` prints what it computes), or, when worker processes read the
recordings, here while it waits for them.
"""

from __future__ import annotations

import contextlib
import hashlib
import subprocess
import sys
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


#: Below this many bytes in all, hashing here is quicker than starting a helper.
HELPER_ABOVE = 64 * 1024 * 1024


def size_on_disk(path: Path) -> int:
    """Bytes of a recording: its file, or the files of a bag directory (0 if unreadable)."""
    try:
        if path.is_dir():
            return sum(p.stat().st_size for p in path.iterdir() if p.is_file())
        return path.stat().st_size
    except OSError:
        return 0


class Fingerprints:
    """The fingerprints of ``paths``, computed by a helper process started now.

    A process rather than a thread: a thread hashing next to the command's
    imports waits for the GIL after every block. Small recordings are hashed
    when asked for, without a helper. Calling it with a path gives
    that path's fingerprint, waiting for the helper if needed; a path the
    helper could not hash is hashed again here, so its error is raised where
    it is asked for.
    """

    def __init__(self, paths: Sequence[Path], *, helper: bool = True) -> None:
        self._paths = [str(p) for p in paths]
        self._done: dict[str, str] | None = None
        self._helper: subprocess.Popen[str] | None = None
        if helper and sum(size_on_disk(p) for p in paths) > HELPER_ABOVE:
            self._helper = subprocess.Popen(
                [sys.executable, "-m", __name__, *self._paths],
                stdout=subprocess.PIPE,
                stderr=subprocess.DEVNULL,
                text=True,
            )

    def wait(self) -> None:
        """Wait until the helper has hashed every path; without one, hash them here now
        (while worker processes read the recordings, this process has nothing else to do)."""
        if self._done is not None:
            return
        self._done = {}
        if self._helper is None:
            for path in self._paths:
                with contextlib.suppress(OSError):  # hashed again when asked, to raise there
                    self._done[path] = fingerprint(Path(path))
            return
        out, _ = self._helper.communicate()
        for line in out.splitlines():
            digest, _, path = line.partition(" ")
            self._done[path] = digest

    def __call__(self, path: Path) -> str:
        self.wait()
        assert self._done is not None
        return self._done.get(str(path)) or fingerprint(path)


def main(paths: Sequence[str]) -> None:
    """Print ``digest path`` for every path that can be hashed."""
    for name in paths:
        try:
            print(fingerprint(Path(name)), name, flush=True)
        except OSError:
            continue


if __name__ == "__main__":
    main(sys.argv[1:])
