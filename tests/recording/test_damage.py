"""Damaged recordings: read up to the damage with a warning, or one clear error when nothing is left."""

from __future__ import annotations

import contextlib
import json
import random
import sqlite3
import struct
from pathlib import Path
from typing import Any, Literal

import pytest

from lira_cli.sim import registry
from lira_cli.writing import write_mcap
from tests.support import CONVENTIONS, Lira, learn_task, load, one_box_demo, one_box_timeline, write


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


def _one_box_mcap(path: Path, compression: Literal["zstd", "none"] = "zstd") -> Path:
    """A ROS 2 MCAP of one box placed, in chunks of 32 kB (zstd, or uncompressed)."""
    timeline = CONVENTIONS["ros2_tf"](one_box_timeline(tail=6.0))
    write_mcap(
        path, timeline, profile="ros2", registry=registry(2), chunk_size=32_000,
        compression=compression,
    )  # fmt: skip
    return path


def test_a_corrupt_chunk_is_damage_not_garbage(tmp_path: Path, lira: Lira) -> None:
    data = bytearray(_one_box_mcap(tmp_path / "full.mcap").read_bytes())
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


def _mcap_records(data: bytes) -> list[tuple[int, int, int]]:
    """``(offset, opcode, length)`` of every top-level record of an MCAP file."""
    import struct

    records, pos = [], 8
    while pos + 9 <= len(data):
        opcode, length = struct.unpack_from("<BQ", data, pos)
        records.append((pos, opcode, length))
        pos += 9 + length
    return records


def test_an_mcap_missing_its_last_byte_is_read_with_a_warning(tmp_path: Path, lira: Lira) -> None:
    full = write(tmp_path / "full.mcap", CONVENTIONS["ros2_tf"](one_box_timeline()), "mcap")
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(full.read_bytes()[:-1])

    topics = lira.json("topics", cut)["recordings"][0]["topics"]
    task, stderr = learn_task(lira, cut, tmp_path)

    assert all(t["count"] > 0 for t in topics)
    assert "summary section cannot be read" in stderr
    assert task["segments"]


def test_a_flipped_bit_in_the_mcap_summary_is_caught_by_its_crc(tmp_path: Path, lira: Lira) -> None:
    import struct

    full = write(tmp_path / "full.mcap", CONVENTIONS["ros2_tf"](one_box_timeline()), "mcap")
    data = bytearray(full.read_bytes())
    _, _, summary_start, _, _ = struct.unpack_from("<BQQQI", data, len(data) - 37)
    data[summary_start + 30] ^= 0x04
    flipped = tmp_path / "flipped.mcap"
    flipped.write_bytes(bytes(data))

    task, stderr = learn_task(lira, flipped, tmp_path)
    (tmp_path / "ref").mkdir()
    reference, _ = learn_task(lira, full, tmp_path / "ref")

    assert "does not match its CRC" in stderr
    assert task["segments"] == reference["segments"]


def test_a_zero_length_mcap_chunk_is_called_damaged_not_cut(tmp_path: Path) -> None:
    import struct

    from lira_cli.recording import open_recording

    full = write(tmp_path / "full.mcap", CONVENTIONS["ros2_tf"](one_box_timeline()), "mcap")
    data = full.read_bytes()
    offset, _, length = next(r for r in _mcap_records(data) if r[1] == 0x06)
    empty = data[:offset] + struct.pack("<BQ", 0x06, 0) + data[offset + 9 + length :]
    broken = tmp_path / "empty_chunk.mcap"
    broken.write_bytes(empty)

    recording = open_recording(broken)
    try:
        list(recording.blocks([t.topic for t in recording.topics()]))
    finally:
        recording.close()

    assert recording.report.damage is not None
    assert "too short to be one" in recording.report.damage
    assert "ends in the middle" not in recording.report.damage


def test_a_summary_asking_for_terabytes_of_message_index_reads_what_the_file_holds(
    tmp_path: Path,
) -> None:
    import contextlib
    import struct
    import tracemalloc

    from lira_cli.demo.inventory import take_inventory
    from lira_cli.errors import LiraError

    full = write(tmp_path / "full.mcap", CONVENTIONS["ros2_tf"](one_box_timeline()), "mcap")
    data = bytearray(full.read_bytes())
    struct.pack_into("<I", data, len(data) - 8 - 4, 0)  # no summary CRC to catch it
    for offset, opcode, _ in _mcap_records(bytes(data)):
        if opcode == 0x08:  # a chunk index: its message index length is now 1 TB
            (map_length,) = struct.unpack_from("<I", data, offset + 9 + 32)
            struct.pack_into("<Q", data, offset + 9 + 32 + 4 + map_length, 10**12)
    damaged = tmp_path / "damaged.mcap"
    damaged.write_bytes(bytes(data))

    tracemalloc.start()
    with contextlib.suppress(LiraError):
        take_inventory(damaged)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()

    assert peak < 50_000_000


def _chunk_damage(tmp_path: Path, lira: Lira, damaged: Path) -> str:
    """Learn ``damaged`` (whose last chunk is damaged): the stderr of a run that must succeed."""
    result = lira("learn", damaged, "-o", tmp_path / "task.json")
    assert result.exit_code == 0, result.stderr
    assert "Traceback" not in result.stderr
    assert [s["action_at_end"] for s in load(tmp_path / "task.json")["segments"]] == [
        "grasp",
        "release",
    ]
    return result.stderr


def test_a_flipped_byte_in_an_uncompressed_mcap_chunk_is_damage_found_by_its_crc(
    tmp_path: Path, lira: Lira
) -> None:
    # No codec to fail first: only the chunk's CRC can tell the byte changed.
    data = bytearray(_one_box_mcap(tmp_path / "full.mcap", "none").read_bytes())
    offset, _, length = [r for r in _mcap_records(bytes(data)) if r[1] == 0x06][-1]
    data[offset + 9 + length // 2] ^= 0x01  # one bit of one byte inside the last chunk's records
    flipped = tmp_path / "flipped.mcap"
    flipped.write_bytes(bytes(data))

    stderr = _chunk_damage(tmp_path, lira, flipped)

    assert f"the chunk at byte {offset} is corrupt (its CRC does not match)" in stderr
    assert "damaged" in stderr


def _rosbag1_chunks(data: bytes) -> list[tuple[int, int]]:
    """``(offset, length)`` of the data of every chunk record (op 0x05) of a ROS1 bag."""
    import struct

    chunks, pos = [], data.index(b"\n") + 1
    while pos + 8 <= len(data):
        (header_length,) = struct.unpack_from("<I", data, pos)
        header = data[pos + 4 : pos + 4 + header_length]
        (data_length,) = struct.unpack_from("<I", data, pos + 4 + header_length)
        if b"op=\x05" in header:
            chunks.append((pos + 8 + header_length, data_length))
        pos += 8 + header_length + data_length
    return chunks


def test_a_flipped_byte_that_breaks_an_lz4_chunk_of_a_ros1_bag_is_damage(
    tmp_path: Path, lira: Lira
) -> None:
    # A ROS1 bag has no checksum, and rosbags writes lz4 frames without one: a byte flipped
    # in a message's literal bytes cannot be seen by any reader. A byte of the frame's
    # descriptor is guarded by its header checksum: that one must be reported.
    full = write(
        tmp_path / "full.bag", CONVENTIONS["franka_ros1"](one_box_timeline(tail=6.0)), "bag-lz4"
    )
    data = bytearray(full.read_bytes())
    chunks = _rosbag1_chunks(bytes(data))
    assert len(chunks) >= 2
    offset, _ = chunks[-1]
    assert data[offset : offset + 4] == b"\x04\x22\x4d\x18"  # the lz4 frame's magic number
    data[offset + 6] ^= 0x01  # the content size, inside the frame descriptor
    flipped = tmp_path / "flipped.bag"
    flipped.write_bytes(bytes(data))

    stderr = _chunk_damage(tmp_path, lira, flipped)

    assert "damaged" in stderr
    assert "recovered" in stderr


@pytest.mark.parametrize("cut", [9, 16, 17])
def test_an_mcap_cut_inside_its_header_record_is_one_error_line_for_topics_and_learn(
    tmp_path: Path, lira: Lira, cut: int
) -> None:
    full = write(tmp_path / "full.mcap", CONVENTIONS["ros2_tf"](one_box_timeline()), "mcap")
    short = tmp_path / "short.mcap"
    short.write_bytes(full.read_bytes()[:cut])

    for result in (lira("topics", short), lira("learn", short, "-o", tmp_path / "t.json")):
        assert result.exit_code == 1
        assert "internal error" not in result.stderr
        assert (
            f"{short}: the recording is damaged and nothing usable could be read" in result.stderr
        )
    assert not (tmp_path / "t.json").exists()


def _ros1_chunks(data: bytes) -> list[tuple[int, int]]:
    """``(start, end)`` of every chunk record of a ROS1 bag, walked from its records."""
    pos, chunks = data.index(b"\n") + 1, []
    while pos + 4 <= len(data):
        (header_length,) = struct.unpack_from("<I", data, pos)
        header = data[pos + 4 : pos + 4 + header_length]
        (data_length,) = struct.unpack_from("<I", data, pos + 4 + header_length)
        end = pos + 8 + header_length + data_length
        if b"op=\x05" in header:
            chunks.append((pos, end))
        pos = end
    return chunks


def _same_task(one: dict[str, Any], other: dict[str, Any]) -> None:
    assert one["segments"] == other["segments"]
    for demo, again in zip(one["demonstrations"], other["demonstrations"], strict=True):
        for key in ("start_time", "duration", "events", "segments", "roles"):
            assert demo[key] == again[key], key


@pytest.mark.parametrize("compression", ["lz4", "bz2"])
def test_a_ros1_bag_cut_inside_its_last_chunk_reads_as_the_recording_stopped_there(
    tmp_path: Path, lira: Lira, compression: str
) -> None:
    messages = CONVENTIONS["franka_ros1"](one_box_timeline(tail=5.0))
    full = write(tmp_path / "full.bag", messages, f"bag-{compression}")  # type: ignore[arg-type]
    data = full.read_bytes()
    start, end = _ros1_chunks(data)[-1]
    cut = tmp_path / "cut.bag"
    cut.write_bytes(data[: start + (end - start) * 3 // 4])

    topics = lira("topics", cut, "--json")
    assert topics.exit_code == 0, topics.stderr
    listing = json.loads(topics.stdout)["recordings"][0]
    last = max(t["last"] for t in listing["topics"])
    stopped = write(
        tmp_path / "stopped.bag",
        [m for m in messages if m[2] <= round(last * 1e9)],
        f"bag-{compression}",  # type: ignore[arg-type]
    )
    expected = json.loads(lira("topics", stopped, "--json").stdout)["recordings"][0]

    assert "lira: warning: " in topics.stderr
    assert "read record by record" in listing["damage"]
    counts = {t["topic"]: t["count"] for t in listing["topics"]}
    # Messages stamped with the last time read may lie after the cut in the file.
    same_time = sum(m[2] == round(last * 1e9) for m in messages)
    missing = {t["topic"]: t["count"] - counts[t["topic"]] for t in expected["topics"]}
    assert all(n >= 0 for n in missing.values())
    assert sum(missing.values()) < same_time
    if compression == "lz4":  # lz4 frames inflate block by block: part of the cut chunk is read
        before = {
            t["topic"]: t["count"] for t in lira.json("topics", full)["recordings"][0]["topics"]
        }
        assert sum(counts.values()) > 0.5 * sum(before.values())
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    learned, stderr = learn_task(lira, cut, tmp_path / "a")
    again, _ = learn_task(lira, stopped, tmp_path / "b")
    assert "read record by record" in stderr
    _same_task(learned, again)


def test_a_ros1_bag_cut_inside_its_only_readable_chunk_is_an_error_not_an_empty_table(
    tmp_path: Path, lira: Lira
) -> None:
    full = write(tmp_path / "full.bag", CONVENTIONS["franka_ros1"](one_box_timeline()), "bag-bz2")
    data = full.read_bytes()
    start, end = _ros1_chunks(data)[0]
    cut = tmp_path / "cut.bag"
    cut.write_bytes(data[: (start + end) // 2])  # a bz2 block inflates whole or not at all

    for result in (lira("topics", cut), lira("topics", cut, "--json"), lira("learn", cut)):
        assert result.exit_code == 1
        assert result.stdout == ""
        assert f"{cut}: the recording is damaged and nothing usable could be read" in result.stderr
        assert "Traceback" not in result.stderr


def test_lira_topics_warns_on_stderr_of_a_ros1_bag_whose_index_is_gone(
    tmp_path: Path, lira: Lira
) -> None:
    full = write(tmp_path / "full.bag", CONVENTIONS["franka_ros1"](one_box_timeline()), "bag-lz4")
    data = full.read_bytes()
    _, end = _ros1_chunks(data)[-1]
    cut = tmp_path / "cut.bag"
    cut.write_bytes(data[: end + 10])  # every chunk, and the index cut

    result = lira("topics", cut)
    listing = lira.json("topics", cut)["recordings"][0]
    whole = lira.json("topics", full)["recordings"][0]

    assert result.exit_code == 0
    assert result.stderr.startswith(f"lira: warning: {cut}: the recording is damaged")
    assert "read record by record" in listing["damage"]
    assert [(t["topic"], t["count"]) for t in listing["topics"]] == [
        (t["topic"], t["count"]) for t in whole["topics"]
    ]
    assert whole["damage"] is None


def _ros1_records(data: bytes) -> list[tuple[int, bytes, int]]:
    """``(start, header, data offset)`` of every top-level record of a ROS1 bag."""
    pos, records = data.index(b"\n") + 1, []
    while pos + 4 <= len(data):
        (header_length,) = struct.unpack_from("<I", data, pos)
        header = data[pos + 4 : pos + 4 + header_length]
        (data_length,) = struct.unpack_from("<I", data, pos + 4 + header_length)
        records.append((pos, header, pos + 8 + header_length))
        pos += 8 + header_length + data_length
    return records


def test_a_damaged_time_in_a_ros1_index_is_a_warning_not_a_topic_spanning_decades(
    tmp_path: Path, lira: Lira
) -> None:
    full = write(tmp_path / "full.bag", CONVENTIONS["franka_ros1"](one_box_timeline()), "bag-bz2")
    data = bytearray(full.read_bytes())
    _, _, at = next(r for r in _ros1_records(bytes(data)) if b"op=\x04" in r[1])
    data[at + 3] ^= 0x40  # the high byte of the first entry's seconds
    damaged = tmp_path / "damaged.bag"
    damaged.write_bytes(bytes(data))

    result = lira("topics", damaged, "--json")
    whole = lira.json("topics", full)["recordings"][0]["topics"]

    assert result.exit_code == 0
    assert f"lira: warning: {damaged}: the recording is damaged (its index is cut or damaged" in (
        result.stderr
    )
    topics = json.loads(result.stdout)["recordings"][0]["topics"]
    assert [(t["topic"], t["count"], t["first"], t["last"]) for t in topics] == [
        (t["topic"], t["count"], t["first"], t["last"]) for t in whole
    ]


def test_a_damaged_time_in_an_mcap_message_index_is_a_warning(tmp_path: Path, lira: Lira) -> None:
    full = write(tmp_path / "full.mcap", CONVENTIONS["ros2_tf"](one_box_timeline()), "mcap")
    data = bytearray(full.read_bytes())
    index = next(offset for offset, opcode, _ in _mcap_records(bytes(data)) if opcode == 0x07)
    data[index + 9 + 6 + 7] ^= 0x40  # the high byte of the first entry's log time
    damaged = tmp_path / "damaged.mcap"
    damaged.write_bytes(bytes(data))

    result = lira("topics", damaged, "--json")

    assert result.exit_code == 0
    assert "message index of the chunk at byte" in result.stderr
    assert "lira: warning: " in result.stderr
    assert all(t["last"] < 2e9 for t in json.loads(result.stdout)["recordings"][0]["topics"])


def test_a_ros1_bag_without_an_index_says_so_once_when_it_is_learned(
    tmp_path: Path, lira: Lira
) -> None:
    data = bytearray(one_box_demo(tmp_path / "full.bag").read_bytes())
    field = data.index(b"index_pos=") + len(b"index_pos=")
    data[field : field + 8] = bytes(8)  # as a recorder that was killed leaves it
    open_bag = tmp_path / "open.bag"
    open_bag.write_bytes(bytes(data))

    task, stderr = learn_task(lira, open_bag, tmp_path)

    assert "it has no index (the recorder did not close it): read record by record" in stderr
    assert stderr.count("read record by record") == 1
    assert [s["action_at_end"] for s in task["segments"]] == ["grasp", "release"]


def test_a_ros1_bag_header_with_an_empty_opcode_is_damage_not_an_internal_error(
    tmp_path: Path, lira: Lira
) -> None:
    data = one_box_demo(tmp_path / "full.bag").read_bytes()
    field = data.index(b"\x04\x00\x00\x00op=\x03")  # the bag header's op field, 4 bytes long
    damaged = tmp_path / "damaged.bag"
    damaged.write_bytes(data[:field] + b"\x03" + data[field + 1 :])  # now 3: "op=" and no value

    result = lira("topics", damaged)

    assert result.exit_code == 0, result.stderr
    assert "internal error" not in result.stderr
    assert "its index is cut or damaged: read record by record" in result.stderr


def test_a_role_lost_to_undecodable_messages_is_said_to_follow_from_the_damage(
    tmp_path: Path, lira: Lira
) -> None:
    bag = one_box_demo(tmp_path / "demo", "ros2_mocap", "rosbag2")
    db = next(bag.rglob("*.db3"))
    rng = random.Random(1)
    with contextlib.closing(sqlite3.connect(db)) as connection:
        rows = connection.execute("SELECT id, length(data) FROM messages").fetchall()
        for row, size in rows:  # half the message blobs overwritten with random bytes
            if rng.random() < 0.5:
                connection.execute(
                    "UPDATE messages SET data = ? WHERE id = ?", (rng.randbytes(size), row)
                )
        connection.commit()

    result = lira("learn", bag, "-o", tmp_path / "task.json")

    assert result.exit_code == 1
    [line] = [x for x in result.stderr.splitlines() if x.startswith("lira: error:")]
    assert "following from the damage (1 message of /tf_static undecodable" in line
    assert line.endswith("repair the recording or record it again")
    assert "--ee" not in line
