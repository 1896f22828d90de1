"""The inventory of a recording: what is usable, cleaned (NaN dropped, quaternions normalised), with warnings."""

from __future__ import annotations

import json
import tracemalloc
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from lira_cli.demo.inventory import clean_pose_samples, take_inventory
from lira_cli.geometry.transforms import FloatArray
from lira_cli.recording.ahead import READ_AHEAD
from lira_cli.sim import Container
from lira_cli.sim.conventions import Msg
from tests.support import (
    CONVENTIONS,
    Lira,
    assert_clean_failure,
    load,
    one_box_messages,
    one_box_timeline,
    write,
)


def _corrupt_target(
    messages: list[Msg], keep: Callable[[int], bool], edit: Callable[[dict[str, Any]], None]
) -> list[Msg]:
    """The target's poses changed by ``edit`` wherever ``keep`` of their time is false."""
    out: list[Msg] = []
    for topic, msgtype, t, fields in messages:
        copied = fields
        if topic == "/vrpn_client_node/target/pose" and not keep(t):
            copied = json.loads(json.dumps(fields))
            edit(copied["pose"])
        out.append((topic, msgtype, t, copied))
    return out


def test_nan_poses_are_dropped_with_a_warning(lira: Lira, tmp_path: Path) -> None:
    messages = one_box_messages()
    t0 = messages[0][2]

    def nan(p: dict[str, Any]) -> None:
        p["position"]["x"] = float("nan")

    sparse = _corrupt_target(messages, lambda t: (t - t0) // 10_000_000 % 10 != 3, nan)
    demo = write(tmp_path / "nan.bag", sparse, "bag")
    out = tmp_path / "t.json"
    result = lira("learn", demo, "-o", out)
    assert result.exit_code == 0, result.stderr
    assert "dropped" in result.stderr
    assert "NaN" in result.stderr
    assert "/vrpn_client_node/target/pose" in result.stderr

    # NaN around the release: no pose of the target at a segment boundary.
    release = t0 + 9_000_000_000
    blind = _corrupt_target(messages, lambda t: abs(t - release) > 1_500_000_000, nan)
    demo = write(tmp_path / "blind.bag", blind, "bag")
    stderr = assert_clean_failure(
        lira("learn", demo, "-o", out, "--force"), 1, "frame 'target'", "--max-gap"
    )
    assert "no sample between" in stderr


def test_non_unit_quaternions_are_normalised_with_a_warning(lira: Lira, tmp_path: Path) -> None:
    def stretch(p: dict[str, Any]) -> None:
        for k in "xyzw":
            p["orientation"][k] *= 1.2

    demo = write(
        tmp_path / "q.bag", _corrupt_target(one_box_messages(), lambda t: False, stretch), "bag"
    )
    out = tmp_path / "t.json"

    result = lira("learn", demo, "-o", out)

    assert result.exit_code == 0, result.stderr
    assert "normalised" in result.stderr
    assert "/vrpn_client_node/target/pose" in result.stderr
    target = next(c for c in load(out)["segments"][1]["candidates"] if c["frames"] == ["target"])
    assert np.linalg.norm(target["relative_goal"]["orientation"]) == pytest.approx(1.0)


@pytest.mark.parametrize("container", ["mcap", "bag", "bag-lz4"])
def test_100_mb_of_images_raise_peak_memory_by_less_than_5_mb(
    tmp_path: Path, container: Container
) -> None:
    assert READ_AHEAD > 0  # with the chunks read ahead in the helper thread
    messages = CONVENTIONS["ros2_tf"](one_box_timeline())
    suffix = ".mcap" if container == "mcap" else ".bag"
    plain = write(tmp_path / f"plain{suffix}", messages, container)
    # 100 MB of 640x480 mono images next to the same messages, in the same chunks.
    image = {
        "header": {"frame_id": "camera"},
        "height": 480,
        "width": 640,
        "encoding": "mono8",
        "step": 640,
        "data": np.random.default_rng(0).integers(0, 255, 640 * 480, dtype=np.uint8),
    }
    t0, t1 = messages[0][2], messages[-1][2]
    frames = [
        ("/camera/image_raw", "sensor_msgs/Image", int(t), image)
        for t in np.linspace(t0, t1, 330, endpoint=False)
    ]
    with_images = write(
        tmp_path / f"images{suffix}", sorted(messages + frames, key=lambda m: m[2]), container
    )
    assert with_images.stat().st_size > plain.stat().st_size + 100_000_000

    def peak(path: Path) -> int:
        tracemalloc.start()
        take_inventory(path)
        _, top = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        return top

    base = peak(plain)
    loaded = peak(with_images)
    # Only a chunk is ever held, and of it only the payloads of the topics used.
    assert loaded - base < 5_000_000, (base, loaded)


# --- Cleaning on its own ---------------------------------------------------------


def unit_quaternions(n: int) -> FloatArray:
    return np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))


def test_samples_with_nan_infinity_or_a_zero_quaternion_are_dropped_with_a_warning() -> None:
    times = np.array([0.0, 0.1, 0.2, 0.3, 0.4])
    positions = np.zeros((5, 3))
    positions[1, 0] = np.nan
    positions[3, 2] = np.inf
    quats = unit_quaternions(5)
    quats[2] = 0.0
    warnings: list[str] = []

    track = clean_pose_samples(times, positions, quats, "d.bag: topic /box", warnings)

    assert track is not None
    assert track.times.tolist() == [0.0, 0.4]
    assert warnings == [
        "d.bag: topic /box: dropped 3 of 5 samples with NaN, infinite or zero values"
    ]


def test_quaternions_that_are_not_unit_are_normalised_with_a_warning() -> None:
    quats = np.array([[0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 2.0], [0.0, 0.0, 0.6, 0.8]])
    warnings: list[str] = []

    track = clean_pose_samples(
        np.arange(3.0), np.zeros((3, 3)), quats, "d.bag: topic /box", warnings
    )

    assert track is not None
    assert track.quaternions.tolist() == [
        [0.0, 0.0, 0.0, 1.0],
        [0.0, 0.0, 0.0, 1.0],
        [0.0, 0.0, 0.6, 0.8],
    ]
    assert warnings == [
        "d.bag: topic /box: normalised 1 quaternions whose norm was not 1 (between 1 and 2)"
    ]


def test_samples_are_sorted_in_time_and_a_repeated_stamp_keeps_its_last_sample() -> None:
    times = np.array([0.2, 0.0, 0.1, 0.1])
    positions = np.c_[[2.0, 0.0, 1.0, 1.5], np.zeros(4), np.zeros(4)]
    warnings: list[str] = []

    track = clean_pose_samples(times, positions, unit_quaternions(4), "d.bag: topic /box", warnings)

    assert track is not None
    assert track.times.tolist() == [0.0, 0.1, 0.2]
    assert track.positions[:, 0].tolist() == [0.0, 1.5, 2.0]
    assert warnings == []


def test_a_topic_with_no_usable_sample_has_no_track() -> None:
    warnings: list[str] = []

    track = clean_pose_samples(
        np.arange(2.0), np.full((2, 3), np.nan), unit_quaternions(2), "d.bag: topic /box", warnings
    )

    assert track is None
    assert warnings == [
        "d.bag: topic /box: dropped 2 of 2 samples with NaN, infinite or zero values"
    ]


def test_the_inventory_keeps_poses_tf_and_grippers_and_finds_topics_by_either_spelling(
    tmp_path: Path,
) -> None:
    inv = take_inventory(write(tmp_path / "d.bag", one_box_messages(), "bag"))

    assert sorted(inv.poses) == [
        "/franka_state_controller/franka_states",
        "/vrpn_client_node/box/pose",
        "/vrpn_client_node/target/pose",
    ]
    assert sorted(inv.grippers) == ["/franka_gripper/joint_states", "/joint_states"]
    assert inv.grippers["/franka_gripper/joint_states"].joints == (
        "panda_finger_joint1",
        "panda_finger_joint2",
    )
    assert inv.tf.frames == ["panda_link0", "world"]
    assert inv.poses["/vrpn_client_node/box/pose"].frame_id == "world"
    assert inv.find_topic("vrpn_client_node/box/pose") == "/vrpn_client_node/box/pose"
    assert inv.find_topic("/shelf") is None
    assert inv.msgtype("/joint_states") == "sensor_msgs/JointState"
    assert inv.warnings == []
    assert inv.reading_warnings() == []


def test_the_inventory_of_a_noisy_target_says_what_it_cleaned(tmp_path: Path) -> None:
    messages = one_box_messages()
    t0 = messages[0][2]

    def nan(p: dict[str, Any]) -> None:
        p["position"]["x"] = float("nan")

    def stretch(p: dict[str, Any]) -> None:
        for k in "xyzw":
            p["orientation"][k] *= 1.2

    noisy = _corrupt_target(messages, lambda t: (t - t0) // 10_000_000 % 10 != 3, nan)
    noisy = _corrupt_target(noisy, lambda t: False, stretch)
    count = sum(m[0] == "/vrpn_client_node/target/pose" for m in messages)

    inv = take_inventory(write(tmp_path / "noisy.bag", noisy, "bag"))

    topic = "/vrpn_client_node/target/pose"
    dropped, normalised = inv.warnings
    assert dropped.startswith(f"{tmp_path / 'noisy.bag'}: topic {topic}: dropped ")
    assert f"of {count} samples with NaN" in dropped
    assert normalised.startswith(f"{tmp_path / 'noisy.bag'}: topic {topic}: normalised ")
    track = inv.poses[topic].track
    assert 0 < len(track.times) < count
    assert np.isfinite(track.positions).all()
    assert np.allclose(np.linalg.norm(track.quaternions, axis=1), 1.0)
