"""ROS1 bags lira writes, read and played by ROS 1's own tools (Debian's python3-rosbag,
roslz4 and ``rosbag play`` into a roscore), not by the libraries lira reads them with.

``.ci/run`` installs Debian's ``ros-core`` where it is missing; elsewhere these tests skip
with one line saying what to install.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import socket
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from rosbags.rosbag1 import Reader

from lira_cli.recording import open_recording

from ..support import SAMPLES, one_box_messages, write

ROS_PYTHON = "/usr/bin/python3"


def _has_ros1(*modules: str) -> bool:
    if not Path(ROS_PYTHON).exists():
        return False
    probe = subprocess.run(
        [ROS_PYTHON, "-c", f"import {', '.join(modules)}"], capture_output=True, check=False
    )
    return probe.returncode == 0


needs_rosbag = pytest.mark.skipif(
    not _has_ros1("rosbag", "roslz4"),
    reason="Debian's python3-rosbag is not installed (apt-get install ros-core; .ci/run does)",
)
needs_roscore = pytest.mark.skipif(
    not (_has_ros1("rosbag", "rospy") and shutil.which("roscore") and shutil.which("rosbag")),
    reason="Debian's roscore and rosbag play are not installed (apt-get install ros-core; "
    ".ci/run does)",
)

#: Prints every message of a bag as ROS 1's rosbag reads it: topic, time, md5, bytes' SHA-256.
DUMP = """
import hashlib, json, sys, rosbag
with rosbag.Bag(sys.argv[1]) as bag:
    print(json.dumps(bag.get_compression_info().compression))
    for topic, raw, t in bag.read_messages(raw=True):
        print(json.dumps([topic, t.to_nsec(), raw[2], hashlib.sha256(raw[1]).hexdigest()]))
"""


def _ros1_messages(bag: Path) -> tuple[str, list[list[object]]]:
    done = subprocess.run(
        [ROS_PYTHON, "-c", DUMP, str(bag)], capture_output=True, text=True, check=False
    )
    assert done.returncode == 0, f"rosbag could not read {bag}: {done.stderr.strip()[-400:]}"
    first, *rest = done.stdout.splitlines()
    return json.loads(first), [json.loads(line) for line in rest]


def _lira_messages(bag: Path) -> list[list[object]]:
    """(topic, time, md5, SHA-256 of the bytes) of every message, as lira reads the bag's
    bytes, with the md5 rosbags' reader gives each connection."""
    with Reader(bag) as reader:
        md5 = {c.topic: c.digest for c in reader.connections}
    recording = open_recording(bag)
    try:
        topics = [t.topic for t in recording.topics()]
        found: list[tuple[int, str, int, str]] = []
        for block in recording.blocks(topics):
            for i in range(len(block)):
                digest = hashlib.sha256(block.payload(i)).hexdigest()
                found.append((int(block.order[i]), block.topic, int(block.times[i]), digest))
    finally:
        recording.close()
    return [[topic, t, md5[topic], digest] for _, topic, t, digest in sorted(found)]


def _by_time(messages: list[list[object]]) -> list[list[object]]:
    return sorted(messages, key=lambda m: (str(m[1]).zfill(20), str(m[0]), str(m[3])))


SAMPLE_BAGS = sorted(SAMPLES.rglob("*.bag"))


@needs_rosbag
@pytest.mark.parametrize("bag", SAMPLE_BAGS, ids=[str(b.relative_to(SAMPLES)) for b in SAMPLE_BAGS])
def test_ros1s_rosbag_reads_every_message_of_a_sample_bag_as_lira_does(bag: Path) -> None:
    compression, theirs = _ros1_messages(bag)
    ours = _lira_messages(bag)
    assert compression == "lz4"
    assert len(theirs) == len(ours) > 100
    assert _by_time(theirs) == _by_time(ours)


@needs_rosbag
@pytest.mark.parametrize("compression", ["none", "bz2", "lz4"])
def test_ros1s_rosbag_reads_every_message_lira_writes(compression: str, tmp_path: Path) -> None:
    container = "bag" if compression == "none" else f"bag-{compression}"
    bag = tmp_path / "demo.bag"
    write(bag, one_box_messages(), container)  # type: ignore[arg-type]
    found, theirs = _ros1_messages(bag)
    assert found == compression
    assert _by_time(theirs) == _by_time(_lira_messages(bag))


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture
def roscore(tmp_path: Path) -> Iterator[dict[str, str]]:
    port = _free_port()
    env = {
        **os.environ,
        "ROS_MASTER_URI": f"http://127.0.0.1:{port}",
        "ROS_HOSTNAME": "127.0.0.1",
        "ROS_HOME": str(tmp_path / "ros"),
        "ROS_LOG_DIR": str(tmp_path / "ros" / "log"),
    }
    core = subprocess.Popen(
        ["roscore", "-p", str(port)],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 60
        while True:
            probe = subprocess.run(
                [
                    ROS_PYTHON,
                    "-c",
                    "import rosgraph, sys; sys.exit(not rosgraph.is_master_online())",
                ],
                env=env,
                capture_output=True,
                check=False,
            )
            if probe.returncode == 0:
                break
            assert core.poll() is None, "roscore ended before it was ready"
            assert time.monotonic() < deadline, "roscore was not ready within 60 s"
            time.sleep(0.2)
        yield env
    finally:
        os.killpg(core.pid, 15)
        core.wait(timeout=30)


#: A rospy node taking any message on the topics named; prints "ready", then one JSON line
#: per message (topic, md5 from the connection header, SHA-256 of the bytes) until killed.
LISTEN = """
import hashlib, json, sys, threading, rospy
rospy.init_node("lira_test_listener", anonymous=True, disable_signals=True)
one_at_a_time = threading.Lock()  # each topic's callbacks run in a thread of their own
def heard(msg, topic):
    line = [topic, msg._connection_header["md5sum"], hashlib.sha256(msg._buff).hexdigest()]
    with one_at_a_time:
        print(json.dumps(line), flush=True)
for topic in sys.argv[1:]:
    rospy.Subscriber(topic, rospy.AnyMsg, heard, callback_args=topic)
print("ready", flush=True)
rospy.spin()
"""


@needs_roscore
def test_rosbag_play_of_a_sample_bag_delivers_its_messages_to_a_rospy_subscriber(
    roscore: dict[str, str],
) -> None:
    bag = SAMPLES / "boxes" / "scenes" / "stack_moved.bag"
    topics = ["/franka_state_controller/franka_states", "/vrpn_client_node/box_black/pose"]
    recorded = [m for m in _lira_messages(bag) if m[0] in topics]
    listener = subprocess.Popen(
        [ROS_PYTHON, "-c", LISTEN, *topics],
        env=roscore,
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )
    try:
        assert listener.stdout is not None
        assert listener.stdout.readline().strip() == "ready"
        # --delay: after advertising, wait for the subscriber to connect, as a user does.
        played = subprocess.run(
            ["rosbag", "play", "--quiet", "--delay", "2", str(bag), "--topics", *topics],
            env=roscore,
            capture_output=True,
            text=True,
            timeout=120,
            check=False,
        )
        assert played.returncode == 0, played.stderr[-400:]
        assert "ROSLZ4" not in played.stderr
        time.sleep(1.0)  # the last messages in flight to the subscriber
    finally:
        listener.terminate()
        out, _ = listener.communicate(timeout=30)
    heard = [json.loads(line) for line in out.splitlines() if line.startswith("[")]
    assert sorted(map(tuple, heard)) == sorted((t, md5, digest) for t, _, md5, digest in recorded)
