"""lira topics: every name whole at any width, the container described, TF as a tree, roles explained."""

from __future__ import annotations

import io
import json
import shutil
from pathlib import Path

import pytest
from rich.console import Console

from lira_cli.cli.render import render_survey
from lira_cli.demo.roles import RoleSpec
from lira_cli.survey import survey
from tests.support import CONVENTIONS, SAMPLES, Lira, one_box_messages, one_box_timeline, write

LONG_TOPIC = "/a_rather_long_namespace/of_a_lab_robot/with_a_camera_and_mocap/vrpn_client_node/box_black/pose"


@pytest.fixture(scope="module")
def recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A demonstration whose mocap topic name is longer than 80 columns, and an unused pose topic."""
    messages = one_box_messages("franka_ros1")
    renamed = [
        (LONG_TOPIC if t == "/vrpn_client_node/box/pose" else t, m, s, f) for t, m, s, f in messages
    ]
    folder = tmp_path_factory.mktemp("topics")
    return write(folder / "long.bag", renamed, "bag")


def header_fields(out: str, path: Path) -> list[str]:
    """The fields of the header of ``lira topics PATH`` (the line that starts with the path
    and its indented continuations), wherever it was broken."""
    lines = out.splitlines()
    assert lines[0].startswith(str(path)), lines[0]
    header = [lines[0][len(str(path)) :]]
    for line in lines[1:]:
        if not line.startswith("  "):
            break
        header.append(line)
    return [field.strip() for field in ",".join(header).split(",") if field.strip()]


STACKING_HEADER = [
    "MCAP",
    "443.9 kB",
    "7 chunks",
    "compression zstd",
    "profile ros2",
    "library lira simulator",
    "6171 messages",
    "25.70 s",
    "2026-01-01 00:10:00 UTC to 2026-01-01 00:10:25 UTC",
]


@pytest.mark.parametrize("width", [80, 200])
@pytest.mark.parametrize("folder", [1, 60, 150])
def test_the_header_breaks_between_its_fields_never_inside_one_whatever_the_paths_length(
    tmp_path: Path, width: int, folder: int
) -> None:
    path = tmp_path / ("d" * folder) / "demo1.mcap"
    path.parent.mkdir()
    shutil.copyfile(SAMPLES / "stacking" / "demo1.mcap", path)
    buffer = io.StringIO()

    render_survey(Console(file=buffer, width=width, color_system=None), survey(path, RoleSpec()))

    out = buffer.getvalue()
    assert header_fields(out, path) == STACKING_HEADER
    lines = out.splitlines()
    header = lines[: 1 + next(i for i, line in enumerate(lines[1:]) if not line.startswith("  "))]
    for field in [str(path), *STACKING_HEADER]:
        assert any(field in line for line in header), (field, header)
    for line in header:  # wider than the console only when one field is
        assert len(line) <= width or line.strip().rstrip(",") in [str(path), *STACKING_HEADER]


@pytest.mark.parametrize("width", [80, 200])
@pytest.mark.parametrize("name", ["long", "stacking"])
def test_every_topic_and_type_name_is_whole_at_any_width(
    recording: Path, width: int, name: str
) -> None:
    path = recording if name == "long" else SAMPLES / "stacking" / "demo1.mcap"
    described = survey(path, RoleSpec())
    buffer = io.StringIO()

    render_survey(Console(file=buffer, width=width, color_system=None), described)

    lines = buffer.getvalue().splitlines()
    for row in described.topics:
        assert any(row.topic in line for line in lines), row.topic
        for msgtype in row.types:
            assert any(msgtype in line for line in lines), msgtype
    assert "…" not in buffer.getvalue()


def test_topics_describes_the_container_and_draws_tf_as_a_tree(lira: Lira) -> None:
    path = SAMPLES / "stacking" / "demo1.mcap"

    out = lira("topics", path).stdout

    assert header_fields(out, path) == STACKING_HEADER
    assert "TF frames" in out
    assert "`-- panda_link0  static  base (a candidate)" in out
    assert "panda_link1  30.0 Hz  robot" in out


def test_topics_json_gives_structured_roles_and_says_why_a_topic_is_not_used(
    lira: Lira, tmp_path: Path
) -> None:
    demo = write(tmp_path / "d.bag", CONVENTIONS["franka_ros1"](one_box_timeline()), "bag")

    named = json.loads(
        lira("topics", demo, "--json", "--frame", "target=/vrpn_client_node/target/pose").stdout
    )
    plain = json.loads(lira("topics", demo, "--json").stdout)

    uses = {t["topic"]: t["use"] for t in plain["recordings"][0]["topics"]}
    assert uses["/vrpn_client_node/box/pose"] == {"role": "frame", "name": "box"}
    assert uses["/franka_state_controller/franka_states"] == {"role": "end-effector"}
    assert plain["recordings"][0]["size"] == demo.stat().st_size
    unused = {t["topic"]: t for t in named["recordings"][0]["topics"]}["/vrpn_client_node/box/pose"]
    assert unused["use"] == {"role": "not used", "reason": "not named with --frame"}
    assert unused["role"] == "not used: not named with --frame"


def test_topics_names_the_container_and_each_topics_encoding(lira: Lira) -> None:
    bag = lira("topics", SAMPLES / "boxes" / "demo1.bag").stdout
    mcap = lira("topics", SAMPLES / "stacking" / "demo1.mcap").stdout
    rosbag2 = json.loads(lira("topics", SAMPLES / "fruit" / "demo1", "--json").stdout)

    assert header_fields(bag, SAMPLES / "boxes" / "demo1.bag")[:4] == [
        "ROS1 bag",
        "252.4 kB",
        "2 chunks",
        "compression lz4",
    ]
    assert "sensor_msgs/JointState (ros1)" in bag
    assert header_fields(mcap, SAMPLES / "stacking" / "demo1.mcap") == STACKING_HEADER
    assert "tf2_msgs/TFMessage (cdr)" in mcap
    described = rosbag2["recordings"][0]
    assert described["container"] == {"storage": "sqlite3", "compression": "zstd per message"}
    assert all(t["encodings"] == ["cdr"] for t in described["topics"])
