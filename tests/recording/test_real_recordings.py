"""Real recordings made by other projects' tools: every one is read, none is a demonstration."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.support import REAL, Lira

REAL_RECORDINGS = [
    "ROS_example.bag",
    "tf_example.bag",
    "tf_example_ros2",
    "tf_example_ros2/tf_example.db3",
    "nav2_turtlebot.mcap",
    "example.bag",
    "example-lz4.bag",
    "example-bz2.bag",
    "talker_sqlite3",
    "topics_and_services_mcap",
    "topics_and_services_mcap/topics_and_services.mcap",
]


needs_real = pytest.mark.skipif(not REAL.is_dir(), reason="../shared/real-recordings is not here")


@needs_real
@pytest.mark.parametrize("name", REAL_RECORDINGS)
def test_topics_reads_every_real_recording(lira: Lira, name: str) -> None:
    result = lira("topics", REAL / name)

    assert result.exit_code == 0, result.stderr
    assert "Traceback" not in result.stderr
    assert result.stdout.strip()


@needs_real
@pytest.mark.parametrize("name", REAL_RECORDINGS)
def test_learn_on_real_recordings_fails_cleanly_without_a_gripper(
    lira: Lira, chdir_tmp: Path, name: str
) -> None:
    result = lira("learn", REAL / name)

    assert result.exit_code == 1
    assert result.stderr.startswith("lira: error: ")
    assert "no gripper found" in result.stderr
    assert "--gripper" in result.stderr
    assert "Traceback" not in result.stderr
    assert not (chdir_tmp / "task.json").exists()


@needs_real
def test_legacy_tf_with_two_connections_on_one_topic(lira: Lira) -> None:
    report = lira.json("topics", REAL / "example.bag")["recordings"][0]

    tf = next(t for t in report["topics"] if t["topic"] == "/tf")
    assert tf["types"] == ["tf/tfMessage"]
    assert tf["connections"] == 2
    assert tf["count"] == 2688
    frames = {f["frame"]: f["parent"] for f in report["tf_frames"]}
    assert frames["turtle1"] == "world"
    assert frames["turtle2"] == "world"


@needs_real
def test_topic_names_without_a_leading_slash(lira: Lira) -> None:
    report = lira.json("topics", REAL / "ROS_example.bag")["recordings"][0]

    topics = {t["topic"]: t for t in report["topics"]}
    assert set(topics) == {"groundtruth", "ORB-SLAM", "S-PTAM"}
    assert topics["groundtruth"]["count"] == 12765
    assert topics["groundtruth"]["rate"] == pytest.approx(14.4, abs=0.1)
    assert report["duration"] == pytest.approx(889.0, abs=0.1)


@needs_real
def test_a_static_tf_message_with_many_edges(lira: Lira) -> None:
    report = lira.json("topics", REAL / "nav2_turtlebot.mcap")["recordings"][0]

    static = [f for f in report["tf_frames"] if f["static"]]
    assert len(static) >= 20
    frames = {f["frame"]: f["parent"] for f in report["tf_frames"]}
    assert frames["base_link"] == "odom"
    assert frames["odom"] == "map"


@needs_real
def test_unparseable_service_schemas_are_reported_skipped_and_warned_about(lira: Lira) -> None:
    report = lira.json("topics", REAL / "topics_and_services_mcap")["recordings"][0]

    topics = {t["topic"]: t for t in report["topics"]}
    assert "cannot be parsed" in topics["/add_two_ints/_service_event"]["problem"]
    assert topics["/add_two_ints/_service_event"]["role"] == "skipped"
    assert topics["/parameter_events"]["problem"] is None
    assert topics["/parameter_events"]["count"] == 7
    stderr = lira("topics", REAL / "topics_and_services_mcap").stderr
    assert "lira: warning: " in stderr
    assert "topic /add_two_ints/_service_event cannot be read" in stderr


@needs_real
def test_rosbag2_whose_metadata_qos_differs_from_the_database(lira: Lira) -> None:
    report = lira.json("topics", REAL / "talker_sqlite3")["recordings"][0]

    topics = {t["topic"]: t for t in report["topics"]}
    assert topics["/topic"]["count"] == 10
    assert topics["/topic"]["types"] == ["std_msgs/String"]


@needs_real
def test_a_damaged_sequence_count_is_decoded_one_by_one_not_unrolled_into_gigabytes(
    lira: Lira, tmp_path: Path
) -> None:
    import resource
    import time

    data = (REAL / "example.bag").read_bytes()
    damaged = tmp_path / "damaged.bag"
    damaged.write_bytes(data[:260676] + data[260681:])  # five bytes cut out of a /tf message
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    start = time.perf_counter()

    result = lira("topics", damaged)

    assert time.perf_counter() - start < 10  # unrolled, it took half a minute and gigabytes
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before < 1_000_000  # KiB
    assert result.exit_code == 0, result.stderr
    assert "lira: warning: " in result.stderr
