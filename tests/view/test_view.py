"""lira view (an MCAP for Foxglove), lira query --view (live over WebSocket) and lira plot."""

from __future__ import annotations

import base64
import json
import re
import socket
import struct
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from google.protobuf.json_format import MessageToDict
from mcap.reader import make_reader

from lira_cli.demo.roles import RoleSpec
from lira_cli.model import load_model, transforms_from_poses
from lira_cli.query import load_scene
from lira_cli.query.grouping import project_goals
from lira_cli.sim.tasks import TASKS
from tests.support import ROOT, SAMPLES, Lira

FOXGLOVE_SCHEMAS = {
    "foxglove.FrameTransforms",
    "foxglove.SceneUpdate",
    "foxglove.PosesInFrame",
    "foxglove.Log",
}


def message_class(name: str, descriptor_set: bytes) -> Any:
    """The protobuf class of ``name`` from a serialised FileDescriptorSet (as Foxglove sends it)."""
    files = descriptor_pb2.FileDescriptorSet.FromString(descriptor_set)
    pool = descriptor_pool.DescriptorPool()
    for file in files.file:
        pool.Add(file)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(name))


def read_view(path: Path) -> list[tuple[str, str, dict[str, Any]]]:
    """``(topic, schema name, message as a dict)`` of every message, checking encodings."""
    messages = []
    classes: dict[int, Any] = {}
    with path.open("rb") as stream:
        reader = make_reader(stream)
        for schema, channel, message in reader.iter_messages():
            assert schema is not None
            assert channel.message_encoding == "protobuf"
            assert schema.encoding == "protobuf"
            assert schema.name in FOXGLOVE_SCHEMAS, schema.name
            if schema.id not in classes:
                classes[schema.id] = message_class(schema.name, schema.data)
            decoded = classes[schema.id].FromString(message.data)
            messages.append((channel.topic, schema.name, MessageToDict(decoded)))
    return messages


def xyz(vector: dict[str, float]) -> np.ndarray:
    return np.array([vector.get(k, 0.0) for k in "xyz"])


def arrows(messages: list[tuple[str, str, dict[str, Any]]], topic: str) -> dict[str, np.ndarray]:
    """Entity id to the position of its arrow, on one SceneUpdate topic."""
    found = {}
    for t, _, message in messages:
        if t == topic:
            for entity in message.get("entities", []):
                for arrow in entity.get("arrows", []):
                    found[entity["id"]] = xyz(arrow["pose"]["position"])
    return found


CUCUMBER_SCENE = SAMPLES / "cucumber_box" / "scenes" / "other_box.json"


def test_view_writes_foxglove_channels_whose_goals_are_the_tasks(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    task = learned["cucumber_box"]  # learned with --pairs
    out = tmp_path / "view.mcap"

    result = lira("view", task, "--scene", CUCUMBER_SCENE, "--demos", "-o", out)

    assert result.exit_code == 0, result.stderr
    messages = read_view(out)
    assert {name for _, name, _ in messages} == FOXGLOVE_SCHEMAS
    model = load_model(task)
    scene = load_scene(CUCUMBER_SCENE, RoleSpec(), None, model.parameters.max_gap)
    # The first segment is met in the scene as it is (nothing is carried yet).
    segment = model.segments[0]
    positions, _, available = project_goals(segment.candidates, scene.frames, model.base_frame)
    drawn = arrows(messages, "/lira/segment1/candidates")
    expected = {f"segment1/candidate{i}": positions[i] for i in np.flatnonzero(available)}
    assert drawn.keys() == expected.keys()
    assert any(len(c.frames) == 2 for c in segment.candidates)
    for key, position in expected.items():
        assert np.abs(drawn[key] - position).max() < 1e-9, key
    goals = next(m for t, _, m in messages if t == "/lira/segment1/goals")
    valid = [i for i in np.flatnonzero(available) if segment.candidates[i].status == "valid"]
    assert len(goals["poses"]) == len(valid)
    groups = [m for t, _, m in messages if t == "/lira/segment1/groups"]
    assert groups
    assert groups[0]["entities"][0]["spheres"]
    paths = [m for t, _, m in messages if t.startswith("/lira/demo")]
    assert len(paths) == len(model.demonstrations)


def test_view_without_a_scene_draws_the_goals_as_in_the_first_demonstration(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    task = learned["stacking"]
    out = tmp_path / "view.mcap"

    result = lira("view", task, "-o", out)

    assert result.exit_code == 0, result.stderr
    messages = read_view(out)
    model = load_model(task)
    first = model.demonstrations[0]
    for k, segment in enumerate(model.segments):
        poses = first.segments[k].frame_poses
        frames = dict(zip(poses, transforms_from_poses(list(poses.values())), strict=True))
        positions, _, available = project_goals(segment.candidates, frames, model.base_frame)
        drawn = arrows(messages, f"/lira/segment{segment.index}/candidates")
        assert len(drawn) == int(available.sum())
        for i in np.flatnonzero(available):
            assert np.abs(drawn[f"segment{segment.index}/candidate{i}"] - positions[i]).max() < 1e-9
    assert not any(t.endswith("/groups") for t, _, _ in messages)


def test_view_and_plot_without_their_extras_name_the_install_command(
    lira: Lira, learned: dict[str, Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import importlib

    real = importlib.import_module

    def missing(name: str, package: str | None = None) -> Any:
        if name.split(".", maxsplit=1)[0] in ("foxglove", "matplotlib"):
            raise ImportError(name)
        return real(name, package)

    monkeypatch.setattr(importlib, "import_module", missing)
    for command, extra, out in (("view", "view", "v.mcap"), ("plot", "plot", "f.png")):
        result = lira(command, learned["cup"], "-o", tmp_path / out)

        assert result.exit_code != 0
        assert f'pip install "lira-cli[{extra}]"' in result.stderr
        assert len(result.stderr.strip().splitlines()) == 1
        assert not (tmp_path / out).exists()


@pytest.mark.parametrize("name", list(TASKS))
def test_plot_draws_one_marker_per_valid_candidate(
    lira: Lira, learned: dict[str, Path], tmp_path: Path, name: str
) -> None:
    model = load_model(learned[name])
    valid = sum(1 for s in model.segments for c in s.candidates if c.status == "valid")

    svg = tmp_path / "figure.svg"
    png = tmp_path / "figure.png"
    assert lira("plot", learned[name], "-o", svg).exit_code == 0
    assert lira("plot", learned[name], "-o", png).exit_code == 0

    root = ET.parse(svg).getroot()
    assert root.tag.endswith("svg")
    assert (root.get("width"), root.get("height")) == ("864pt", "403.2pt")
    ids = [e.get("id", "") for e in root.iter()]
    assert sum(1 for i in ids if i.startswith("valid-top-")) == valid
    assert sum(1 for i in ids if i.startswith("valid-side-")) == valid
    head = png.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n"
    assert struct.unpack(">II", head[16:24]) == (1200, 560)


def test_plot_refuses_another_format(lira: Lira, learned: dict[str, Path], tmp_path: Path) -> None:
    result = lira("plot", learned["cup"], "-o", tmp_path / "figure.jpg")

    assert result.exit_code != 0
    assert ".svg or a .png" in result.stderr


# --- lira query --view ----------------------------------------------------------


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _next_update(ws: Any, cls: Any) -> dict[str, Any] | None:
    """The next SceneUpdate on subscription 7 within 5 s, None when none comes."""
    try:
        while True:
            frame = ws.recv(timeout=5)
            if isinstance(frame, bytes) and frame[0] == 1:
                (subscription,) = struct.unpack_from("<I", frame, 1)
                assert subscription == 7
                return dict(MessageToDict(cls.FromString(frame[13:])))
    except TimeoutError:
        return None


def test_query_view_serves_the_groups_and_updates_them_after_an_answer(
    learned: dict[str, Path], tmp_path: Path
) -> None:
    from websockets.sync.client import connect
    from websockets.typing import Subprotocol

    task = tmp_path / "task.json"
    task.write_text(learned["stacking"].read_text())
    port = free_port()
    process = subprocess.Popen(
        [sys.executable, "-m", "lira_cli", "query", str(task), "--scene",
         str(SAMPLES / "stacking" / "scenes" / "scenario_2.json"), "--protocol", "jsonl",
         "--view", "--view-port", str(port), "--dry-run"],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
    )  # fmt: skip
    assert process.stdin is not None
    assert process.stdout is not None
    try:
        first = json.loads(process.stdout.readline())
        while first["event"] == "resolved":  # segments lira need not ask about
            first = json.loads(process.stdout.readline())
        assert first["event"] in ("ask", "rule"), first  # a rule question shows its first segment
        # Offered as Foxglove and Lichtblick offer them; the SDK's server speaks the protocol
        # under its new name, foxglove.sdk.v1 (the same messages as foxglove.websocket.v1).
        protocols = [Subprotocol("foxglove.websocket.v1"), Subprotocol("foxglove.sdk.v1")]
        with connect(f"ws://127.0.0.1:{port}", subprotocols=protocols) as ws:
            assert ws.subprotocol in protocols
            channels: dict[str, Any] = {}
            while "/lira/groups" not in channels:
                message = ws.recv(timeout=10)
                if isinstance(message, str) and json.loads(message)["op"] == "advertise":
                    channels.update({c["topic"]: c for c in json.loads(message)["channels"]})
            channel = channels["/lira/groups"]
            assert channel["schemaName"] == "foxglove.SceneUpdate"
            assert channel["encoding"] == "protobuf"
            ws.send(
                json.dumps(
                    {"op": "subscribe", "subscriptions": [{"id": 7, "channelId": channel["id"]}]}
                )
            )
            cls = message_class("foxglove.SceneUpdate", base64.b64decode(channel["schema"]))
            # The server takes the subscription in its own thread: an answer given before
            # it has may be published to nobody, so answer until an update arrives.
            update = None
            for _ in range(3):
                process.stdin.write(json.dumps({"answer": "no"}) + "\n")
                process.stdin.flush()
                second = json.loads(process.stdout.readline())
                assert second["event"] == "ask", second
                update = _next_update(ws, cls)
                if update is not None:
                    break
            assert update is not None, "no update after three answers"
        texts = [t["text"] for t in update["entities"][0]["texts"]]
        proposed = [t for t in texts if t.startswith("proposed: ")]
        assert proposed == ["proposed: " + ", ".join("+".join(f) for f in second["group"])]
        assert len(texts) == second["groups_left"]
    finally:
        process.stdin.close()
        process.wait(timeout=20)
    assert process.returncode in (0, 130)
    assert re.search(
        r"view: open ws://127\.0\.0\.1:\d+", process.stderr.read() if process.stderr else ""
    )


def test_query_view_on_a_port_in_use_is_one_clear_error(
    lira: Lira, learned: dict[str, Path]
) -> None:
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        scene = SAMPLES / "boxes" / "scenes" / "stack_broken.json"
        result = lira(
            "query", learned["boxes"], "--scene", scene, "--view", "--view-port", port, "--dry-run"
        )

    assert result.exit_code != 0
    assert f"--view-port {port}: the Foxglove server cannot start" in result.stderr
    assert "internal error" not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
