"""The same demonstration given twice is refused, whether as the same file or as a copy in
another container; different demonstrations never are."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from lira_cli.sim.conventions import franka_ros1
from tests.support import (
    Lira,
    assert_clean_failure,
    load,
    one_box_messages,
    one_box_timeline,
    sample_demos,
    write,
)


def _convert(bag: Path, folder: Path, storage: str) -> Path:
    """``rosbags-convert`` of a ROS1 bag into a rosbag2 bag, as a user would run it."""
    target = folder / f"converted-{storage}"
    convert = Path(sys.executable).with_name("rosbags-convert")
    subprocess.run(
        [str(convert), "--src", str(bag), "--dst", str(target), "--dst-storage", storage],
        check=True,
        capture_output=True,
    )
    return target


@pytest.mark.parametrize("storage", ["sqlite3", "mcap"])
def test_a_bag_and_its_rosbags_convert_copy_are_one_demonstration(
    lira: Lira, tmp_path: Path, storage: str
) -> None:
    bag = sample_demos("boxes")[0]
    copy = _convert(bag, tmp_path, storage)

    result = lira("learn", bag, copy, "-o", tmp_path / "task.json")

    line = assert_clean_failure(result, 2, "records the same demonstration as", str(bag))
    assert "another container" in line
    assert not (tmp_path / "task.json").exists()


def test_a_converted_copy_is_refused_through_into_as_well(lira: Lira, tmp_path: Path) -> None:
    bag = sample_demos("boxes")[0]
    task = tmp_path / "task.json"
    assert lira("learn", bag, "-o", task).exit_code == 0
    before = task.read_bytes()

    result = lira("learn", _convert(bag, tmp_path, "sqlite3"), "--into", task)

    assert_clean_failure(result, 2, "records the same demonstration as", "(already in the task)")
    assert task.read_bytes() == before


def test_the_same_messages_in_mcap_and_in_a_rosbag2_bag_are_one_demonstration(
    lira: Lira, tmp_path: Path
) -> None:
    messages = one_box_messages("ros2_tf")
    mcap = write(tmp_path / "demo.mcap", messages, "mcap")
    bag = write(tmp_path / "demo2", messages, "rosbag2")

    result = lira("learn", mcap, bag, "-o", tmp_path / "task.json")

    assert_clean_failure(result, 2, "records the same demonstration as")


def test_demonstrations_that_share_their_start_are_not_refused(lira: Lira, tmp_path: Path) -> None:
    # The same hand and the same noise up to the release, then one waits longer.
    first = write(tmp_path / "a.bag", franka_ros1(one_box_timeline(seed=1, tail=0.5)), "bag")
    second = write(tmp_path / "b.bag", franka_ros1(one_box_timeline(seed=1, tail=1.5)), "bag")
    other = write(tmp_path / "c.bag", franka_ros1(one_box_timeline(seed=2)), "bag")

    result = lira("learn", first, second, other, "-o", tmp_path / "task.json", "--force")

    assert result.exit_code == 0, result.stderr
    recorded = [d["recorded"] for d in load(tmp_path / "task.json")["demonstrations"]]
    assert len(set(recorded)) == 3


def test_the_same_motion_with_an_object_elsewhere_is_another_demonstration(
    lira: Lira, tmp_path: Path
) -> None:
    # A scripted demonstration replayed with sim time reset: the arm and gripper samples are
    # the same, the cup is not where it was.
    messages = one_box_messages("franka_ros1")
    stamp = messages[0][2]

    def cup(x: float) -> list[Any]:
        def at(ns: int) -> dict[str, Any]:
            return {
                "header": {"stamp": {"sec": ns // 10**9, "nanosec": ns % 10**9}, "frame_id": "world"},
                "pose": {"position": {"x": x, "y": 0.3, "z": 0.0},
                         "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}},
            }  # fmt: skip

        times = [stamp + k * 10**8 for k in range(300)]
        return [
            ("/vrpn_client_node/cup/pose", "geometry_msgs/PoseStamped", t, at(t)) for t in times
        ]

    first = write(tmp_path / "a.bag", sorted([*messages, *cup(0.4)], key=lambda m: m[2]), "bag")
    second = write(tmp_path / "b.bag", sorted([*messages, *cup(0.6)], key=lambda m: m[2]), "bag")

    result = lira("learn", first, second, "-o", tmp_path / "task.json", "--force")

    assert result.exit_code == 0, result.stderr
    assert "records the same demonstration" not in result.stderr


def test_a_copy_in_the_same_container_is_not_called_another_container(
    lira: Lira, tmp_path: Path
) -> None:
    messages = one_box_messages("franka_ros1")
    first = write(tmp_path / "a.bag", messages, "bag")
    second = write(tmp_path / "b.bag", messages, "bag-lz4")  # other bytes, the same samples

    result = lira("learn", first, second, "-o", tmp_path / "task.json")

    line = assert_clean_failure(result, 2, "records the same demonstration as")
    assert "another container" not in line


# Every sample task (two demonstrations for boxes) still learns: tests/learn/test_golden.py.
