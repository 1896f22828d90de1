"""Opening a path: a clear error when it does not exist or is no recording lira can read."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.support import Lira, assert_clean_failure


@pytest.mark.parametrize("command", ["learn", "topics"])
def test_a_path_that_does_not_exist_is_a_usage_error(
    lira: Lira, chdir_tmp: Path, command: str
) -> None:
    result = lira(command, "missing.bag")

    stderr = assert_clean_failure(result, 2, "missing.bag", "no such file")
    assert len(stderr.strip().splitlines()) == 1
    assert not (chdir_tmp / "task.json").exists()


def test_a_file_that_is_not_a_recording_is_refused(lira: Lira, chdir_tmp: Path) -> None:
    (chdir_tmp / "notes.bag").write_text("these are my notes, not a bag\n")
    (chdir_tmp / "empty.mcap").write_bytes(b"")

    assert_clean_failure(
        lira("learn", "notes.bag"), 1, "notes.bag", "not a recording lira can read"
    )
    assert_clean_failure(lira("topics", "empty.mcap"), 1, "empty.mcap", "empty")
    assert not (chdir_tmp / "task.json").exists()


def test_a_bag_of_an_older_format_is_refused_naming_the_format(lira: Lira, chdir_tmp: Path) -> None:
    (chdir_tmp / "fake.bag").write_bytes(b"#ROSBAG V1.2\nold format")

    assert_clean_failure(lira("learn", "fake.bag"), 1, "fake.bag", "format 2.0")
