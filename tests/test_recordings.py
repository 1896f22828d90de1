"""Reading every container and encoding, including files written by other tools and damaged ones."""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from mcap.writer import Writer as McapWriter
from rosbags.rosbag1 import Writer as Bag1Writer

from lira_cli.sim import registry
from lira_cli.sim.conventions import ros2_tf
from lira_cli.writing import TypeRegistry
from tests.support import (
    CONVENTIONS,
    REAL,
    SAMPLES,
    Lira,
    learn_task,
    load,
    one_box_timeline,
    segment_candidates,
    valid,
    write,
)

# --- Real recordings made by other projects' tools ----------------------------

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
def test_unparseable_service_schemas_are_reported_and_skipped(lira: Lira) -> None:
    report = lira.json("topics", REAL / "topics_and_services_mcap")["recordings"][0]

    topics = {t["topic"]: t for t in report["topics"]}
    assert "cannot be parsed" in topics["/add_two_ints/_service_event"]["problem"]
    assert topics["/add_two_ints/_service_event"]["role"] == "skipped"
    assert topics["/parameter_events"]["problem"] is None
    assert topics["/parameter_events"]["count"] == 7


@needs_real
def test_rosbag2_whose_metadata_qos_differs_from_the_database(lira: Lira) -> None:
    report = lira.json("topics", REAL / "talker_sqlite3")["recordings"][0]

    topics = {t["topic"]: t for t in report["topics"]}
    assert topics["/topic"]["count"] == 10
    assert topics["/topic"]["types"] == ["std_msgs/String"]


# --- Recordings lira did not write itself -------------------------------------


def test_ros2_mcap_written_by_mcap_ros2(tmp_path: Path, lira: Lira) -> None:
    from mcap_ros2.writer import Writer as Ros2Writer

    path = tmp_path / "mcap_ros2.mcap"
    defs = registry(2)
    with path.open("wb") as stream:
        writer = Ros2Writer(stream)
        schemas: dict[str, Any] = {}
        for topic, msgtype, time_ns, fields in ros2_tf(one_box_timeline()):
            if msgtype not in schemas:
                schemas[msgtype] = writer.register_msgdef(
                    defs.fullname(msgtype), defs.definition(msgtype)[0]
                )
            writer.write_message(
                topic, schemas[msgtype], _ros2_dict(fields), log_time=time_ns, publish_time=time_ns
            )
        writer.finish()

    task, _ = learn_task(lira, path, tmp_path)

    assert valid(task, 1) == ["box"]
    assert segment_candidates(task, 2)["box"] == ("eliminated", "manipulated")


def _ros2_dict(fields: Any) -> Any:
    if isinstance(fields, dict):
        return {k: _ros2_dict(v) for k, v in fields.items()}
    if isinstance(fields, list):
        return [_ros2_dict(v) for v in fields]
    return fields


IDL = {
    "builtin_interfaces/msg/Time": "module builtin_interfaces { module msg { struct Time { int32 sec; uint32 nanosec; }; }; };",
    "std_msgs/msg/Header": '#include "builtin_interfaces/msg/Time.idl"\nmodule std_msgs { module msg { struct Header { builtin_interfaces::msg::Time stamp; string frame_id; }; }; };',
    "geometry_msgs/msg/Point": "module geometry_msgs { module msg { struct Point { double x; double y; double z; }; }; };",
    "geometry_msgs/msg/Quaternion": "module geometry_msgs { module msg { struct Quaternion { double x; double y; double z; double w; }; }; };",
    "geometry_msgs/msg/Pose": '#include "geometry_msgs/msg/Point.idl"\n#include "geometry_msgs/msg/Quaternion.idl"\nmodule geometry_msgs { module msg { struct Pose { geometry_msgs::msg::Point position; geometry_msgs::msg::Quaternion orientation; }; }; };',
    "geometry_msgs/msg/PoseStamped": '#include "std_msgs/msg/Header.idl"\n#include "geometry_msgs/msg/Pose.idl"\nmodule geometry_msgs { module msg { struct PoseStamped { std_msgs::msg::Header header; geometry_msgs::msg::Pose pose; }; }; };',
    "std_msgs/msg/Float64": "module std_msgs { module msg { struct Float64 { double data; }; }; };",
}
SEPARATOR = "=" * 80 + "\n"


def _idl_text(*names: str) -> str:
    return "".join(f"{SEPARATOR}IDL: {name}\n{IDL[name]}\n" for name in names)


def test_ros2idl_schemas_with_pose_topics_and_a_float_gripper(tmp_path: Path, lira: Lira) -> None:
    tl = one_box_timeline()
    defs = registry(2)
    path = tmp_path / "idl.mcap"
    pose_idl = _idl_text(
        "geometry_msgs/msg/PoseStamped",
        "std_msgs/msg/Header",
        "builtin_interfaces/msg/Time",
        "geometry_msgs/msg/Pose",
        "geometry_msgs/msg/Point",
        "geometry_msgs/msg/Quaternion",
    )
    with path.open("wb") as stream:
        writer = McapWriter(stream)
        writer.start(profile="ros2", library="test")
        pose_schema = writer.register_schema(
            "geometry_msgs/msg/PoseStamped", "ros2idl", pose_idl.encode()
        )
        float_schema = writer.register_schema(
            "std_msgs/msg/Float64", "ros2idl", _idl_text("std_msgs/msg/Float64").encode()
        )
        channels = {
            "/robot/ee_pose": writer.register_channel("/robot/ee_pose", "cdr", pose_schema),
            "/gripper/width": writer.register_channel("/gripper/width", "cdr", float_schema),
            "/mocap/box/pose": writer.register_channel("/mocap/box/pose", "cdr", pose_schema),
            "/mocap/target/pose": writer.register_channel("/mocap/target/pose", "cdr", pose_schema),
        }
        for i in range(0, len(tl.times), 4):
            t_ns = round(tl.times[i] * 1e9)
            stamp = {"sec": t_ns // 10**9, "nanosec": t_ns % 10**9}
            items = [
                ("/robot/ee_pose", tl.ee2base[i]),
                ("/mocap/box/pose", tl.objects["box"][i]),
                ("/mocap/target/pose", tl.objects["target"][i]),
            ]
            for topic, transform in items:
                p = transform[:3, 3]
                from lira_cli.geometry.transforms import pq_from_transforms

                q = pq_from_transforms(transform[np.newaxis])[1][0]
                fields = {
                    "header": {"stamp": stamp, "frame_id": "panda_link0"},
                    "pose": {
                        "position": dict(zip("xyz", p, strict=True)),
                        "orientation": dict(zip("xyzw", q, strict=True)),
                    },
                }
                writer.add_message(
                    channels[topic], t_ns, defs.serialize("geometry_msgs/PoseStamped", fields), t_ns
                )
            writer.add_message(
                channels["/gripper/width"],
                t_ns,
                defs.serialize("std_msgs/Float64", {"data": float(tl.width[i])}),
                t_ns,
            )
        writer.finish()

    task, _ = learn_task(lira, path, tmp_path)

    assert task["base_frame"] == "panda_link0"
    assert task["demonstrations"][0]["roles"]["ee"] == "/robot/ee_pose"
    assert task["demonstrations"][0]["roles"]["gripper"] == "/gripper/width"
    assert valid(task, 1) == ["box"]


def test_ros1_bag_with_legacy_tf_several_publishers_and_no_leading_slashes(
    tmp_path: Path, lira: Lira
) -> None:
    ros1 = TypeRegistry(
        1,
        {
            "tf/tfMessage": "geometry_msgs/TransformStamped[] transforms\n",
            "tf2_msgs/TFMessage": "geometry_msgs/TransformStamped[] transforms\n",
        },
    )
    path = tmp_path / "legacy.bag"
    with Bag1Writer(path) as writer:
        conns: dict[tuple[str, str], Any] = {}

        def conn(topic: str, msgtype: str, callerid: str) -> Any:
            key = (topic, callerid)
            if key not in conns:
                text, md5 = ros1.definition(msgtype)
                conns[key] = writer.add_connection(
                    topic, ros1.fullname(msgtype), msgdef=text, md5sum=md5, callerid=callerid
                )
            return conns[key]

        for topic, msgtype, t_ns, fields in ros2_tf(one_box_timeline(), objects="tf_world"):
            if topic in ("/tf", "/tf_static"):
                for item in fields["transforms"]:
                    item["header"]["seq"] = 0
                mocap = fields["transforms"][0]["header"]["frame_id"] == "world" and topic == "/tf"
                c = conn(
                    topic,
                    "tf/tfMessage" if topic == "/tf" else "tf2_msgs/TFMessage",
                    "/mocap" if mocap else "/robot",
                )
                writer.write(c, t_ns, ros1.serialize(c.msgtype, fields))
            else:
                fields["header"]["seq"] = 0
                c = conn(topic.lstrip("/"), msgtype, "/robot")
                writer.write(c, t_ns, ros1.serialize(msgtype, fields))

    report = lira.json("topics", path)["recordings"][0]
    tf = next(t for t in report["topics"] if t["topic"] == "/tf")
    assert tf["connections"] == 2
    assert tf["types"] == ["tf/tfMessage"]

    task, _ = learn_task(lira, path, tmp_path)

    assert task["demonstrations"][0]["roles"]["gripper"] == "joint_states"
    assert task["demonstrations"][0]["roles"]["ee"] == "tf:panda_hand_tcp"
    assert valid(task, 1) == ["box"]


def test_a_channel_with_a_broken_schema_is_skipped_not_fatal(tmp_path: Path, lira: Lira) -> None:
    messages = CONVENTIONS["ros2_tf"](one_box_timeline())
    path = tmp_path / "broken.mcap"
    defs = registry(2)
    with path.open("wb") as stream:
        writer = McapWriter(stream)
        writer.start(profile="ros2", library="test")
        broken = writer.register_schema(
            "custom_msgs/msg/Broken", "ros2msg", b"this is ! not a @ definition"
        )
        empty = writer.register_schema("custom_msgs/msg/Empty", "ros2msg", b"")
        bad_channel = writer.register_channel("/camera/broken", "cdr", broken)
        empty_channel = writer.register_channel("/camera/empty", "cdr", empty)
        ids: dict[tuple[str, str], int] = {}
        for topic, msgtype, t_ns, fields in messages:
            if (topic, msgtype) not in ids:
                sid = writer.register_schema(
                    defs.fullname(msgtype), "ros2msg", defs.definition(msgtype)[0].encode()
                )
                ids[(topic, msgtype)] = writer.register_channel(topic, "cdr", sid)
            writer.add_message(ids[(topic, msgtype)], t_ns, defs.serialize(msgtype, fields), t_ns)
            writer.add_message(bad_channel, t_ns, b"\x00\x01\x00\x00garbage", t_ns)
            writer.add_message(empty_channel, t_ns, b"\x00\x01\x00\x00", t_ns)
        writer.finish()

    report = lira.json("topics", path)["recordings"][0]
    topics = {t["topic"]: t for t in report["topics"]}
    assert "cannot be parsed" in topics["/camera/broken"]["problem"]
    assert "no definition" in topics["/camera/empty"]["problem"]
    assert report["roles"]["ee"] == "tf:panda_hand_tcp"

    task, _ = learn_task(lira, path, tmp_path)
    assert valid(task, 1) == ["box"]


# --- Damage -------------------------------------------------------------------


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


def test_a_rosbag2_compressed_per_file(tmp_path: Path, lira: Lira) -> None:
    from lira_cli.writing import write_rosbag2

    bag = tmp_path / "zipped"
    write_rosbag2(
        bag, CONVENTIONS["ros2_tf"](one_box_timeline()), registry=registry(2), compression="file"
    )
    assert [p.suffix for p in bag.iterdir() if p.name != "metadata.yaml"] == [".zstd"]

    task, _ = learn_task(lira, bag, tmp_path)

    assert valid(task, 1) == ["box"]
    assert task["demonstrations"][0]["format"] == "rosbag2 (sqlite3)"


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


def test_a_bag_directory_without_metadata_is_read_from_its_storage(
    tmp_path: Path, lira: Lira
) -> None:
    bag = write(tmp_path / "bag", CONVENTIONS["ros2_tf"](one_box_timeline()), "rosbag2")
    (bag / "metadata.yaml").unlink()

    task, _ = learn_task(lira, bag, tmp_path)
    assert valid(task, 1) == ["box"]

    # The storage file on its own too.
    task, _ = learn_task(lira, bag / "bag.db3", tmp_path)
    assert valid(task, 1) == ["box"]


def test_copying_a_bag_keeps_its_fingerprint(tmp_path: Path, lira: Lira) -> None:
    bag = (
        write(tmp_path / "a" / "demo", CONVENTIONS["ros2_tf"](one_box_timeline()), "rosbag2")
        if (tmp_path / "a").mkdir() is None
        else None
    )
    assert bag is not None
    copy = tmp_path / "b"
    shutil.copytree(bag, copy)
    first, _ = learn_task(lira, bag, tmp_path)
    second, _ = learn_task(lira, copy, tmp_path)
    assert first["demonstrations"][0]["sha256"] == second["demonstrations"][0]["sha256"]


def test_a_corrupt_chunk_is_damage_not_garbage(tmp_path: Path, lira: Lira) -> None:
    from lira_cli.writing import write_mcap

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


def test_a_db3_with_compressed_messages_and_no_metadata(tmp_path: Path, lira: Lira) -> None:
    bag = tmp_path / "nometa"
    bag.mkdir()
    shutil.copy(SAMPLES / "fruit" / "demo1" / "demo1.db3", bag / "demo1.db3")

    task, stderr = learn_task(lira, bag, tmp_path)

    assert "could not be decoded" not in stderr
    assert len(task["segments"]) == 4


def test_an_unusable_metadata_file_is_a_warning(tmp_path: Path, lira: Lira) -> None:
    bag = write(tmp_path / "bag", CONVENTIONS["ros2_tf"](one_box_timeline()), "rosbag2")
    (bag / "metadata.yaml").write_text("rosbag2_bagfile_information: [not, a, mapping\n")

    task, stderr = learn_task(lira, bag, tmp_path)

    assert "metadata.yaml could not be used" in stderr
    assert valid(task, 1) == ["box"]
