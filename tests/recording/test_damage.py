"""Damaged recordings: read up to the damage with a warning, or one clear error when nothing is left."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from lira_cli.sim import registry
from lira_cli.writing import write_mcap
from tests.support import CONVENTIONS, Lira, learn_task, load, one_box_timeline, write


@pytest.mark.parametrize(
    ("container", "suffix"),
    [("mcap", ".mcap"), ("bag", ".bag"), ("bag-lz4", ".bag"), ("bag-bz2", ".bag")],
)
def test_a_truncated_recording_is_read_up_to_the_damage(
    tmp_path: Path, lira: Lira, container: Any, suffix: str
) -> None:
    convention = CONVENTIONS["franka_ros1" if container.startswith("bag") else "ros2_tf"]
    full = write(tmp_path / f"full{suffix}", convention(one_box_timeline(tail=5.0)), container)
    cut = tmp_path / f"cut{suffix}"
    data = full.read_bytes()
    cut.write_bytes(data[: int(len(data) * 0.8)])

    task, stderr = learn_task(lira, cut, tmp_path)

    assert "damaged" in stderr
    assert "recovered" in stderr
    assert [s["action_at_end"] for s in task["segments"]] == ["grasp", "release"]


@pytest.mark.parametrize(("container", "suffix"), [("mcap", ".mcap"), ("bag", ".bag")])
def test_a_recording_cut_before_any_message_fails(
    tmp_path: Path, lira: Lira, container: Any, suffix: str
) -> None:
    convention = CONVENTIONS["franka_ros1" if container.startswith("bag") else "ros2_tf"]
    full = write(tmp_path / f"full{suffix}", convention(one_box_timeline()), container)
    cut = tmp_path / f"cut{suffix}"
    cut.write_bytes(full.read_bytes()[:600])

    result = lira("learn", cut, "-o", tmp_path / "task.json")

    assert result.exit_code == 1
    assert str(cut) in result.stderr
    assert "Traceback" not in result.stderr
    assert not (tmp_path / "task.json").exists()


def test_a_cut_rosbag2_with_mcap_storage(tmp_path: Path, lira: Lira) -> None:
    bag = write(
        tmp_path / "bag", CONVENTIONS["ros2_tf"](one_box_timeline(tail=5.0)), "rosbag2-mcap"
    )
    storage = bag / "bag.mcap"
    data = storage.read_bytes()
    storage.write_bytes(data[: int(len(data) * 0.8)])

    task, stderr = learn_task(lira, bag, tmp_path)

    assert "damaged" in stderr
    assert [s["action_at_end"] for s in task["segments"]] == ["grasp", "release"]


def test_a_corrupt_chunk_is_damage_not_garbage(tmp_path: Path, lira: Lira) -> None:
    full = tmp_path / "full.mcap"
    write_mcap(
        full,
        CONVENTIONS["ros2_tf"](one_box_timeline(tail=6.0)),
        profile="ros2",
        registry=registry(2),
        chunk_size=32_000,
    )
    data = bytearray(full.read_bytes())
    middle = int(len(data) * 0.85)
    data[middle : middle + 200] = bytes(200)
    corrupt = tmp_path / "corrupt.mcap"
    corrupt.write_bytes(bytes(data))

    result = lira("learn", corrupt, "-o", tmp_path / "task.json")

    assert "damaged" in result.stderr
    assert "RuntimeWarning" not in result.stderr
    assert "inf)" not in result.stderr
    assert "Traceback" not in result.stderr
    assert result.exit_code == 0, result.stderr
    assert [s["action_at_end"] for s in load(tmp_path / "task.json")["segments"]] == [
        "grasp",
        "release",
    ]


def _with_a_blob(path: Path, container: Any) -> Path:
    """A demonstration with one 3 MB message of zeros (a few hundred bytes compressed)."""
    messages = CONVENTIONS["ros2_tf" if container == "mcap" else "franka_ros1"](one_box_timeline())
    t = messages[len(messages) // 2][2]
    blob = ("/blob", "std_msgs/String", t, {"data": "\0" * 3_000_000})
    return write(path, sorted([*messages, blob], key=lambda m: m[2]), container)


@pytest.mark.parametrize(
    ("container", "suffix"), [("mcap", ".mcap"), ("bag-lz4", ".bag"), ("bag-bz2", ".bag")]
)
def test_a_chunk_that_declares_more_than_the_limit_is_refused_before_inflating(
    tmp_path: Path, lira: Lira, monkeypatch: pytest.MonkeyPatch, container: Any, suffix: str
) -> None:
    from lira_cli.recording import codecs

    path = _with_a_blob(tmp_path / f"bomb{suffix}", container)
    monkeypatch.setattr(codecs, "MAX_INFLATE", 1_000_000)

    result = lira("learn", path, "-o", tmp_path / "t.json")

    assert "decompression bomb" in result.stderr
    assert "Traceback" not in result.stderr
    assert "internal error" not in result.stderr


def test_a_chunk_that_inflates_past_its_declared_size_is_stopped_there(tmp_path: Path) -> None:
    import struct

    from lira_cli.recording import open_recording

    path = _with_a_blob(tmp_path / "liar.mcap", "mcap")
    data = bytearray(path.read_bytes())
    # Every chunk record (opcode 0x06) now says it holds 100 bytes: each is a little bomb.
    pos = 8
    while pos + 9 <= len(data):
        opcode, length = struct.unpack_from("<BQ", data, pos)
        if opcode == 0x06:
            struct.pack_into("<Q", data, pos + 9 + 16, 100)
        pos += 9 + length
    path.write_bytes(bytes(data))

    recording = open_recording(path)
    try:
        list(recording.blocks([t.topic for t in recording.topics()]))
    finally:
        recording.close()

    assert recording.report.damage is not None
    assert "more than the 100 bytes it declares" in recording.report.damage
