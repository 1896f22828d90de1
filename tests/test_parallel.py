"""Recordings read in worker processes: results, warnings, progress and failures as one by one."""

from __future__ import annotations

from pathlib import Path

import pytest

from lira_cli.errors import RecordingError, Warn
from lira_cli.parallel import ReadAhead
from tests.support import Lira, load, one_box_demo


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
