"""Recordings read in worker processes: results, warnings, progress and failures as one by one."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from lira_cli.errors import RecordingError, Warn
from lira_cli.parallel import WORKER_BYTES, ReadAhead
from tests.live.servers import eventually
from tests.support import CONVENTIONS, Lira, load, one_box_demo, one_box_timeline, write


def _counting(path: Path, warn: Warn, progress: object) -> str:
    """Reads nothing: says its path, and reports 1 of 2 and 2 of 2 done."""
    warn(f"{path.name} read")
    if callable(progress):
        progress(1, 2)
    if path.name == "bad":
        msg = f"{path}: damaged"
        raise RecordingError(msg)
    return path.name


def test_results_and_warnings_come_back_in_the_order_of_the_paths() -> None:
    paths = [Path(f"r{i}") for i in range(5)]
    said: list[str] = []
    done: list[str] = []

    results = ReadAhead(paths, _counting, 2).results(
        said.append, meanwhile=lambda: done.append("x")
    )

    assert results == [p.name for p in paths]
    assert said == [f"{p.name} read" for p in paths]
    assert done == ["x"]


def test_the_progress_of_a_worker_reaches_this_process() -> None:
    seen: list[tuple[str, int, int | None]] = []

    def progress(path: Path) -> object:
        return lambda done, total: seen.append((path.name, done, total))

    ReadAhead([Path("one")], _counting, 1).results(lambda _: None, progress)  # type: ignore[arg-type]

    assert seen == [("one", 1, 2)]


def test_the_first_failure_in_path_order_is_raised_after_the_warnings_before_it() -> None:
    said: list[str] = []

    with pytest.raises(RecordingError, match="bad: damaged"):
        ReadAhead([Path("a"), Path("bad"), Path("c")], _counting, 2).results(said.append)

    assert said == ["a read"]


def test_one_recording_read_in_a_worker_learns_the_same_task(
    lira: Lira, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    demo = one_box_demo(tmp_path / "demo.bag")
    here = lira("learn", demo, "-o", tmp_path / "here.json", "--workers", "1")
    # Any recording is large enough for a worker of its own now (the default for large ones).
    monkeypatch.setattr("lira_cli.parallel.WORKER_BYTES", 0)
    used: list[int] = []
    results = ReadAhead.results

    def counted(self: ReadAhead[object], *args: object, **kwargs: object) -> list[object]:
        used.append(len(self.paths))
        return results(self, *args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(ReadAhead, "results", counted)
    ahead = lira("learn", demo, "-o", tmp_path / "ahead.json")

    assert used == [1]

    assert here.exit_code == ahead.exit_code == 0, ahead.stderr
    assert load(tmp_path / "here.json") == load(tmp_path / "ahead.json")
    assert here.stderr.replace("here.json", "T") == ahead.stderr.replace("ahead.json", "T")


def _children(pid: int) -> set[int]:
    """The processes ``pid`` has forked (Linux: /proc)."""
    found: set[int] = set()
    for task in Path(f"/proc/{pid}/task").glob("*"):
        with contextlib.suppress(OSError):
            found |= {int(c) for c in (task / "children").read_text().split()}
    return found


def _alive(pid: int) -> bool:
    """Running, not a zombie waiting to be reaped."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state != "Z"


@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="needs Linux's /proc")
def test_a_worker_ends_within_a_second_when_lira_is_killed(tmp_path: Path) -> None:
    # Over WORKER_BYTES: the recording is read in a forked worker.
    messages = CONVENTIONS["ros2_tf"](one_box_timeline())
    image = {"header": {"frame_id": "camera"}, "height": 480, "width": 640,
             "encoding": "mono8", "step": 640,
             "data": np.random.default_rng(0).integers(0, 255, 640 * 480, dtype=np.uint8)}  # fmt: skip
    t0, t1 = messages[0][2], messages[-1][2]
    frames = [("/camera/image_raw", "sensor_msgs/Image", int(t), image)
              for t in np.linspace(t0, t1, 70, endpoint=False)]  # fmt: skip
    big = write(tmp_path / "big.mcap", sorted(messages + frames, key=lambda m: m[2]), "mcap")
    assert big.stat().st_size > WORKER_BYTES
    lira = subprocess.Popen(
        [sys.executable, "-m", "lira_cli", "learn", str(big), "-o", str(tmp_path / "t.json")],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    workers: set[int] = set()
    try:
        assert eventually(lambda: bool(_children(lira.pid)) or lira.poll() is not None)
        workers = _children(lira.pid)
        lira.kill()  # SIGKILL: nothing of lira's own clean-up runs
        lira.wait()
        assert workers, "lira ended before its worker could be seen"
        # The kernel's signal is at once; a second is a margin of over 100x.
        assert eventually(lambda: not any(_alive(w) for w in workers), 1.0)
    finally:
        for worker in workers:
            with contextlib.suppress(ProcessLookupError):
                os.kill(worker, signal.SIGKILL)
