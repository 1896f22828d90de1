"""rosbag2 directories: compression, missing or unusable metadata, the storage file on its own."""

from __future__ import annotations

import shutil
from pathlib import Path

from lira_cli.sim import registry
from lira_cli.writing import write_rosbag2
from tests.support import (
    CONVENTIONS,
    SAMPLES,
    Lira,
    learn_task,
    one_box_demo,
    one_box_timeline,
    valid,
)


def test_a_rosbag2_compressed_per_file(tmp_path: Path, lira: Lira) -> None:
    bag = tmp_path / "zipped"
    write_rosbag2(
        bag, CONVENTIONS["ros2_tf"](one_box_timeline()), registry=registry(2), compression="file"
    )
    assert [p.suffix for p in bag.iterdir() if p.name != "metadata.yaml"] == [".zstd"]

    task, _ = learn_task(lira, bag, tmp_path)

    assert valid(task, 1) == ["box"]
    assert task["demonstrations"][0]["format"] == "rosbag2 (sqlite3)"


def test_a_bag_directory_without_metadata_is_read_from_its_storage(
    tmp_path: Path, lira: Lira
) -> None:
    bag = one_box_demo(tmp_path / "bag", "ros2_tf", "rosbag2")
    (bag / "metadata.yaml").unlink()

    task, _ = learn_task(lira, bag, tmp_path)
    assert valid(task, 1) == ["box"]

    # The storage file on its own too.
    task, _ = learn_task(lira, bag / "bag.db3", tmp_path)
    assert valid(task, 1) == ["box"]


def test_a_db3_with_compressed_messages_and_no_metadata(tmp_path: Path, lira: Lira) -> None:
    bag = tmp_path / "nometa"
    bag.mkdir()
    shutil.copy(SAMPLES / "fruit" / "demo1" / "demo1.db3", bag / "demo1.db3")

    task, stderr = learn_task(lira, bag, tmp_path)

    assert "could not be decoded" not in stderr
    assert len(task["segments"]) == 4


def test_an_unusable_metadata_file_is_a_warning(tmp_path: Path, lira: Lira) -> None:
    bag = one_box_demo(tmp_path / "bag", "ros2_tf", "rosbag2")
    (bag / "metadata.yaml").write_text("rosbag2_bagfile_information: [not, a, mapping\n")

    task, stderr = learn_task(lira, bag, tmp_path)

    assert "metadata.yaml could not be used" in stderr
    assert valid(task, 1) == ["box"]


def test_copying_a_bag_keeps_its_fingerprint(tmp_path: Path, lira: Lira) -> None:
    (tmp_path / "a").mkdir()
    bag = one_box_demo(tmp_path / "a" / "demo", "ros2_tf", "rosbag2")
    assert bag.is_dir()
    copy = tmp_path / "b"
    shutil.copytree(bag, copy)
    first, _ = learn_task(lira, bag, tmp_path)
    second, _ = learn_task(lira, copy, tmp_path)
    assert first["demonstrations"][0]["sha256"] == second["demonstrations"][0]["sha256"]


def test_one_bad_blob_in_a_compressed_bag_is_skipped_and_counted(
    tmp_path: Path, lira: Lira
) -> None:
    import sqlite3

    from tests.support import CONVENTIONS, one_box_timeline, write

    bag = write(tmp_path / "bag", CONVENTIONS["ros2_tf"](one_box_timeline()), "rosbag2-zstd")
    db = next(bag.glob("*.db3"))
    with sqlite3.connect(db) as conn:
        (row,) = conn.execute(
            "SELECT m.id FROM messages m JOIN topics t ON m.topic_id = t.id "
            "WHERE t.name = '/joint_states' ORDER BY m.timestamp LIMIT 1 OFFSET 10"
        ).fetchone()
        conn.execute("UPDATE messages SET data = ? WHERE id = ?", (b"\x28\xb5\x2f\xfdgarbage", row))

    result = lira("learn", bag, "-o", tmp_path / "task.json")

    assert result.exit_code == 0, result.stderr
    assert "1 message of /joint_states could not be decoded and was skipped" in result.stderr
    assert "damaged" not in result.stderr
