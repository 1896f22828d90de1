"""Reading blocks as columns gives exactly the arrays that decoding every message gives.

Each recording is collected twice, once with the columnar reader and once
with rosbags decoding message by message, and every array is compared bit for
bit: the sample data, the real recordings of other projects, and recordings
written here with the real writers holding every type the columnar reader
handles, with odd frame_id lengths, several connections on one topic, big-
and little-endian CDR and damaged messages.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from rosbags.rosbag1 import Writer as Bag1Writer
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as Bag2Writer

from lira_cli.demo.inventory import topic_kinds
from lira_cli.extract import Collector, collect
from lira_cli.recording import open_recording
from lira_cli.sim.franka_msgs import ROS1_TYPES, ROS2_TYPES
from lira_cli.writing.typesys import TypeRegistry
from tests.recording.test_real_recordings import REAL_RECORDINGS as ALL_REAL
from tests.support import REAL, SAMPLES

T0 = 1_767_225_600_000_000_000


def collected(path: Path, *, columnar: bool) -> tuple[Collector, Any]:
    recording = open_recording(path)
    try:
        kinds = topic_kinds(recording.topics())
        return collect(recording, kinds, columnar=columnar), recording.report
    finally:
        recording.close()


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


def assert_same(path: Path) -> int:
    """Collect ``path`` both ways, assert every array is equal; the messages read as columns."""
    columns, column_report = collected(path, columnar=True)
    messages, message_report = collected(path, columnar=False)

    assert list(columns.poses) == list(messages.poses)
    for topic, acc in columns.poses.items():
        other = messages.poses[topic]
        assert (acc.frame_ids, acc.child_frame_id) == (other.frame_ids, other.child_frame_id)
        assert all(map(same_bits, acc.arrays(), other.arrays())), topic
    assert list(columns.tf.edges) == list(messages.tf.edges)
    for key, edge in columns.tf.edges.items():
        assert edge.static == messages.tf.edges[key].static
        assert all(map(same_bits, edge.arrays(), messages.tf.edges[key].arrays())), key
    assert list(columns.joints) == list(messages.joints)
    for topic, joints in columns.joints.items():
        theirs = messages.joints[topic]
        assert (joints.names_seen, joints.fingers) == (theirs.names_seen, theirs.fingers)
        assert all(map(same_bits, joints.arrays(), theirs.arrays())), topic
    assert list(columns.scalars) == list(messages.scalars)
    for topic, scalar in columns.scalars.items():
        assert all(map(same_bits, scalar.arrays(), messages.scalars[topic].arrays())), topic
    assert column_report == message_report
    assert messages.read_as_columns == 0
    return columns.read_as_columns


# --- recordings written here -----------------------------------------------------


def _name(rng: np.random.Generator) -> str:
    """A frame id of any length from 0 to 12, so fields after it sit at odd offsets."""
    return "".join(rng.choice(list("abc_/xyz0"), int(rng.integers(0, 13))))


def _stamp(rng: np.random.Generator) -> dict[str, int]:
    return {"sec": int(rng.integers(1, 2**31)), "nanosec": int(rng.integers(0, 10**9))}


def _header(rng: np.random.Generator) -> dict[str, Any]:
    return {"stamp": _stamp(rng), "frame_id": _name(rng)}


def _pose(rng: np.random.Generator) -> dict[str, Any]:
    return {
        "position": dict(zip("xyz", rng.normal(size=3).tolist(), strict=True)),
        "orientation": dict(zip("xyzw", rng.normal(size=4).tolist(), strict=True)),
    }


def _transform(rng: np.random.Generator) -> dict[str, Any]:
    return {
        "header": _header(rng),
        "child_frame_id": _name(rng),
        "transform": {
            "translation": dict(zip("xyz", rng.normal(size=3).tolist(), strict=True)),
            "rotation": dict(zip("xyzw", rng.normal(size=4).tolist(), strict=True)),
        },
    }


def _joints(rng: np.random.Generator) -> dict[str, Any]:
    names = [["j1", "finger_joint1", "finger_joint2"], ["finger_joint1"], ["arm"]][
        int(rng.integers(0, 3))
    ]
    return {
        "header": _header(rng),
        "name": names,
        "position": rng.normal(size=len(names)).tolist(),
        "velocity": rng.normal(size=int(rng.integers(0, 2))).tolist(),
    }


#: topic -> (type, message maker); /tf gets 0 to 3 transforms a message.
def _streams(ros1: bool) -> dict[str, tuple[str, Callable[[np.random.Generator], dict[str, Any]]]]:
    streams: dict[str, tuple[str, Callable[[np.random.Generator], dict[str, Any]]]] = {
        "/tf": (
            "tf2_msgs/TFMessage",
            lambda r: {"transforms": [_transform(r) for _ in range(int(r.integers(0, 4)))]},
        ),
        "/tf_static": ("tf2_msgs/TFMessage", lambda r: {"transforms": [_transform(r)]}),
        "/mocap/box": (
            "geometry_msgs/PoseStamped",
            lambda r: {"header": _header(r), "pose": _pose(r)},
        ),
        "/vicon/cup": ("geometry_msgs/TransformStamped", _transform),
        "/amcl_pose": (
            "geometry_msgs/PoseWithCovarianceStamped",
            lambda r: {"header": _header(r), "pose": {"pose": _pose(r)}},
        ),
        "/odom": (
            "nav_msgs/Odometry",
            lambda r: {
                "header": _header(r),
                "child_frame_id": _name(r),
                "pose": {"pose": _pose(r)},
            },
        ),
        "/franka_gripper/joint_states": ("sensor_msgs/JointState", _joints),
        "/gripper/width": ("std_msgs/Float64", lambda r: {"data": float(r.normal())}),
        "/gripper/width32": ("std_msgs/Float32", lambda r: {"data": float(r.normal())}),
        "/gripper/closed": ("std_msgs/Bool", lambda r: {"data": bool(r.integers(0, 2))}),
    }
    if ros1:
        streams["/franka_state_controller/franka_states"] = (
            "franka_msgs/FrankaState",
            lambda r: {"header": _header(r), "O_T_EE": r.normal(size=16).tolist()},
        )
    return streams


def _messages(ros1: bool, count: int = 60, seed: int = 0) -> Iterator[tuple[str, str, int, Any]]:
    rng = np.random.default_rng(seed)
    streams = _streams(ros1)
    for i in range(count):
        for topic, (msgtype, make) in streams.items():
            yield topic, msgtype, T0 + i * 10_000_000 + int(rng.integers(0, 1000)), make(rng)


def write_bag(path: Path, compression: str | None = None) -> Path:
    """A ROS1 bag with two publishers (connections) on every topic."""
    registry = TypeRegistry(1, ROS1_TYPES)
    writer = Bag1Writer(path)
    writer.chunk_threshold = 4096
    if compression:
        writer.set_compression(Bag1Writer.CompressionFormat[compression])
    with writer:
        connections: dict[tuple[str, int], Any] = {}
        for n, (topic, msgtype, time, fields) in enumerate(_messages(ros1=True)):
            key = (topic, n % 2)
            if key not in connections:
                text, md5 = registry.definition(msgtype)
                connections[key] = writer.add_connection(
                    topic,
                    registry.fullname(msgtype),
                    msgdef=text,
                    md5sum=md5,
                    callerid=f"/node{n % 2}",
                )
            writer.write(connections[key], time, registry.serialize(msgtype, fields))
    return path


def write_mcap(path: Path, profile: str) -> Path:
    """An MCAP file with two channels on every topic: little- and big-endian CDR, or ROS1."""
    registry = TypeRegistry(
        1 if profile == "ros1" else 2, ROS1_TYPES if profile == "ros1" else ROS2_TYPES
    )
    with path.open("wb") as stream:
        writer = McapWriter(stream, chunk_size=4096, compression=CompressionType.ZSTD)
        writer.start(profile=profile, library="lira tests")
        channels: dict[tuple[str, int], int] = {}
        for n, (topic, msgtype, time, fields) in enumerate(_messages(ros1=profile == "ros1")):
            key = (topic, n % 2)
            if key not in channels:
                text, _ = registry.definition(msgtype)
                name = registry.fullname(msgtype)
                schema = writer.register_schema(
                    name=name, encoding=f"{profile}msg", data=text.encode()
                )
                channels[key] = writer.register_channel(
                    topic=topic,
                    message_encoding="ros1" if profile == "ros1" else "cdr",
                    schema_id=schema,
                )
            message = registry.build(msgtype, fields)
            name = registry.fullname(msgtype)
            if profile == "ros1":
                data = bytes(registry.store.serialize_ros1(message, name))
            else:
                data = bytes(registry.store.serialize_cdr(message, name, little_endian=n % 2 == 0))
            writer.add_message(channels[key], log_time=time, data=data, publish_time=time)
        writer.finish()  # type: ignore[no-untyped-call]
    return path


def write_rosbag2(path: Path) -> Path:
    """A rosbag2 sqlite3 bag, every ROS2 type."""
    registry = TypeRegistry(2, ROS2_TYPES)
    with Bag2Writer(path, version=9, storage_plugin=StoragePlugin.SQLITE3) as writer:
        connections: dict[str, Any] = {}
        for topic, msgtype, time, fields in _messages(ros1=False):
            if topic not in connections:
                connections[topic] = writer.add_connection(
                    topic, registry.fullname(msgtype), typestore=registry.store
                )
            writer.write(connections[topic], time, registry.serialize(msgtype, fields))
    return path


WRITTEN = {
    "bag": lambda tmp: write_bag(tmp / "all.bag"),
    "bag-lz4": lambda tmp: write_bag(tmp / "all.bag", "LZ4"),
    "mcap-cdr-both-endians": lambda tmp: write_mcap(tmp / "all.mcap", "ros2"),
    "mcap-ros1": lambda tmp: write_mcap(tmp / "all.mcap", "ros1"),
    "rosbag2-sqlite3": lambda tmp: write_rosbag2(tmp / "bag"),
}


@pytest.mark.parametrize("kind", list(WRITTEN))
def test_columns_equal_per_message_decoding_of_every_type(tmp_path: Path, kind: str) -> None:
    path = WRITTEN[kind](tmp_path)

    read_as_columns = assert_same(path)

    ros1 = kind.startswith("bag") or kind == "mcap-ros1"
    assert read_as_columns == 60 * len(_streams(ros1))


def test_damaged_messages_are_decoded_one_by_one_and_counted(tmp_path: Path) -> None:
    # Every tenth PoseStamped loses its last byte: rosbags refuses those, and so must the columns.
    registry = TypeRegistry(2, ROS2_TYPES)
    path = tmp_path / "cut.mcap"
    rng = np.random.default_rng(3)
    with path.open("wb") as stream:
        writer = McapWriter(stream, chunk_size=4096, compression=CompressionType.NONE)
        writer.start(profile="ros2", library="lira tests")
        text, _ = registry.definition("geometry_msgs/PoseStamped")
        schema = writer.register_schema(
            name="geometry_msgs/msg/PoseStamped", encoding="ros2msg", data=text.encode()
        )
        channel = writer.register_channel(
            topic="/mocap/box", message_encoding="cdr", schema_id=schema
        )
        for i in range(100):
            data = registry.serialize(
                "geometry_msgs/PoseStamped", {"header": _header(rng), "pose": _pose(rng)}
            )
            data = data[:-5] if i % 10 == 3 else data
            writer.add_message(channel, log_time=T0 + i, data=data, publish_time=T0 + i)
        writer.finish()  # type: ignore[no-untyped-call]

    read_as_columns = assert_same(path)

    columns, report = collected(path, columnar=True)
    assert report.undecodable == {"/mocap/box": 10}
    assert read_as_columns == 90
    assert len(columns.poses["/mocap/box"].arrays()[0]) == 90


SAMPLE_RECORDINGS = sorted(
    p
    for p in SAMPLES.rglob("*")
    if p.suffix in (".mcap", ".bag", ".db3") and "scenes" not in p.parts
)


@pytest.mark.parametrize("path", SAMPLE_RECORDINGS, ids=lambda p: str(p.relative_to(SAMPLES)))
def test_columns_equal_per_message_decoding_on_sample_data(path: Path) -> None:
    assert assert_same(path) > 0


#: Directories are read as a whole; the storage files inside them are read by the other tests.
REAL_RECORDINGS = [name for name in ALL_REAL if "/" not in name]


@pytest.mark.skipif(not REAL.is_dir(), reason="../shared/real-recordings is not here")
@pytest.mark.parametrize("name", REAL_RECORDINGS)
def test_columns_equal_per_message_decoding_on_real_recordings(name: str) -> None:
    assert_same(REAL / name)


def test_json_channels_are_decoded_one_by_one(tmp_path: Path) -> None:
    path = tmp_path / "json.mcap"
    with path.open("wb") as stream:
        writer = McapWriter(stream)
        writer.start(profile="", library="lira tests")
        schema = writer.register_schema(
            name="geometry_msgs/PoseStamped",
            encoding="jsonschema",
            data=json.dumps({"type": "object"}).encode(),
        )
        channel = writer.register_channel(
            topic="/mocap/box", message_encoding="json", schema_id=schema
        )
        for i in range(5):
            pose = {"header": {"frame_id": "world"}, "pose": {"position": {"x": i}}}
            writer.add_message(
                channel, log_time=T0 + i, data=json.dumps(pose).encode(), publish_time=T0 + i
            )
        writer.finish()  # type: ignore[no-untyped-call]

    assert assert_same(path) == 0
