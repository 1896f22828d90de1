"""Recordings lira did not write: other writers, ROS2 IDL schemas, several publishers, broken schemas."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from mcap.writer import Writer as McapWriter
from mcap_ros2.writer import Writer as Ros2Writer
from rosbags.rosbag1 import Writer as Bag1Writer

from lira_cli.sim import registry
from lira_cli.sim.conventions import ros2_tf
from lira_cli.writing import TypeRegistry
from tests.support import CONVENTIONS, Lira, learn_task, one_box_timeline, segment_candidates, valid


def test_ros2_mcap_written_by_mcap_ros2(tmp_path: Path, lira: Lira) -> None:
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
        writer.finish()  # type: ignore[no-untyped-call]  # not annotated upstream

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
        writer.finish()  # type: ignore[no-untyped-call]  # not annotated upstream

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
        writer.finish()  # type: ignore[no-untyped-call]  # not annotated upstream

    report = lira.json("topics", path)["recordings"][0]
    topics = {t["topic"]: t for t in report["topics"]}
    assert "cannot be parsed" in topics["/camera/broken"]["problem"]
    assert "no definition" in topics["/camera/empty"]["problem"]
    assert report["roles"]["ee"] == "tf:panda_hand_tcp"

    task, _ = learn_task(lira, path, tmp_path)
    assert valid(task, 1) == ["box"]
