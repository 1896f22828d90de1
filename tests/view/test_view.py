"""lira view (an MCAP for Foxglove), lira query --view (live over WebSocket) and lira plot."""

from __future__ import annotations

import json
import re
import socket
import struct
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from google.protobuf.json_format import MessageToDict
from mcap.reader import make_reader

from lira_cli.demo.roles import RoleSpec
from lira_cli.model import load_model, transforms_from_poses
from lira_cli.query import load_scene
from lira_cli.query.placing import project_goals
from lira_cli.sim.tasks import TASKS
from tests.foxglove_ws import message_class, next_message, subscribe
from tests.support import ROOT, SAMPLES, Lira

FOXGLOVE_SCHEMAS = {"foxglove.FrameTransforms", "foxglove.SceneUpdate", "foxglove.Log"}
SECOND = 1_000_000_000
Message = tuple[str, str, dict[str, Any], int]


def read_view(path: Path) -> list[Message]:
    """``(topic, schema name, message as a dict, log time)`` of every message in time order."""
    messages = []
    classes: dict[int, Any] = {}
    with path.open("rb") as stream:
        reader = make_reader(stream)
        for schema, channel, message in reader.iter_messages(log_time_order=True):
            assert schema is not None
            assert channel.message_encoding == "protobuf"
            assert schema.encoding == "protobuf"
            assert schema.name in FOXGLOVE_SCHEMAS, schema.name
            if schema.id not in classes:
                classes[schema.id] = message_class(schema.name, schema.data)
            decoded = classes[schema.id].FromString(message.data)
            messages.append((channel.topic, schema.name, MessageToDict(decoded), message.log_time))
    return messages


def _ns(duration: str | None) -> int | None:
    """A protobuf Duration as MessageToDict spells it (``"1.500s"``), in ns; None when unset."""
    if not duration:
        return None
    return round(float(duration.removesuffix("s")) * SECOND)


def replay(messages: list[Message], topic: str, at: int) -> dict[str, tuple[dict[str, Any], int]]:
    """The entities of ``topic`` a viewer shows at log time ``at``: id to (entity, published at).

    SceneUpdates are applied in time order as the viewers do: deletions first (all, or by
    id), then the entities; an entity with a lifetime is gone once ``at`` is past it.
    """
    shown: dict[str, tuple[dict[str, Any], int]] = {}
    for t, _, message, log_time in messages:
        if t != topic or log_time > at:
            continue
        for deletion in message.get("deletions", []):
            if deletion.get("type", "MATCHING_ID") == "ALL":
                shown.clear()
            else:
                shown.pop(deletion.get("id", ""), None)
        for entity in message.get("entities", []):
            shown[entity.get("id", "")] = (entity, log_time)
    alive = {}
    for key, (entity, log_time) in shown.items():
        life = _ns(entity.get("lifetime"))
        if life is None or at <= log_time + life:
            alive[key] = (entity, log_time)
    return alive


def xyz(vector: dict[str, float]) -> np.ndarray:
    return np.array([vector.get(k, 0.0) for k in "xyz"])


def tip(arrow: dict[str, Any]) -> np.ndarray:
    """Where an ArrowPrimitive points to: its pose's x axis, shaft and head long."""
    q = arrow["pose"]["orientation"]
    u, w = np.array([q.get(k, 0.0) for k in "xyz"]), q.get("w", 0.0)
    x = np.array([1.0, 0.0, 0.0])
    along = 2 * np.dot(u, x) * u + (w * w - np.dot(u, u)) * x + 2 * w * np.cross(u, x)
    length = arrow.get("shaftLength", 0.0) + arrow.get("headLength", 0.0)
    return np.asarray(xyz(arrow["pose"]["position"]) + along * length)


def arrows(shown: dict[str, tuple[dict[str, Any], int]]) -> dict[str, np.ndarray]:
    """Entity id to where its arrow points."""
    return {
        key: tip(entity["arrows"][0]) for key, (entity, _) in shown.items() if entity.get("arrows")
    }


def texts(shown: dict[str, tuple[dict[str, Any], int]]) -> list[tuple[np.ndarray, str]]:
    """Every label shown (in the base frame's entities): where and what."""
    return [
        (xyz(t["pose"]["position"]), t["text"])
        for entity, _ in shown.values()
        if not entity.get("frameLocked")
        for t in entity.get("texts", [])
    ]


def start_of(messages: list[Message]) -> int:
    return min(log_time for *_, log_time in messages)


CUCUMBER_SCENE = SAMPLES / "cucumber_box" / "scenes" / "other_box.json"
BOXES_SCENE = SAMPLES / "boxes" / "scenes" / "stack_broken.json"


def test_view_shows_one_segment_at_a_time_with_the_tasks_goals(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    task = learned["cucumber_box"]  # learned with --pairs
    out = tmp_path / "view.mcap"

    result = lira("view", task, "--scene", CUCUMBER_SCENE, "--demos", "-o", out)

    assert result.exit_code == 0, result.stderr
    messages = read_view(out)
    assert {name for _, name, _, _ in messages} == FOXGLOVE_SCHEMAS
    start = start_of(messages)
    model = load_model(task)
    scene = load_scene(CUCUMBER_SCENE, RoleSpec(), None, model.parameters.max_gap)
    # The first segment is met in the scene as it is (nothing is carried yet).
    segment = model.segments[0]
    positions, _, available = project_goals(segment.candidates, scene.frames, model.base_frame)
    drawn = arrows(replay(messages, "/lira/candidates", start + SECOND // 2))
    expected = {f"candidate{i}": positions[i] for i in np.flatnonzero(available)}
    assert drawn.keys() == expected.keys()
    assert any(len(c.frames) == 2 for c in segment.candidates)
    for key, position in expected.items():
        assert np.abs(drawn[key] - position).max() < 1e-6, key
    # At every tenth of a second, each topic shows what one update published, never two.
    end = max(log_time for *_, log_time in messages)
    for at in range(start, end + 1, SECOND // 10):
        for topic in ("/lira/candidates", "/lira/groups", "/lira/demos"):
            published = {log_time for _, log_time in replay(messages, topic, at).values()}
            assert len(published) <= 1, (topic, (at - start) / SECOND)
    for k in range(len(model.segments)):
        at = start + k * SECOND + SECOND // 2
        for topic in ("/lira/candidates", "/lira/groups"):
            shown = replay(messages, topic, at)
            assert {t for _, t in shown.values()} == {start + k * SECOND}, (topic, k)
        caption = replay(messages, "/lira/candidates", at)["caption"][0]["texts"][0]["text"]
        assert caption.startswith(f"segment {k + 1} of {len(model.segments)}")
    groups = replay(messages, "/lira/groups", start + SECOND // 2)
    assert any(entity.get("spheres") for entity, _ in groups.values())
    # The demonstrations follow the segments, one path at a time.
    paths = [(m, t) for topic, _, m, t in messages if topic == "/lira/demos"]
    assert len(paths) == len(model.demonstrations)
    assert not replay(messages, "/lira/candidates", paths[0][1])


def test_view_draws_every_frame_as_a_named_box_that_moves_with_it(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    task = learned["boxes"]
    out = tmp_path / "view.mcap"

    assert lira("view", task, "--scene", BOXES_SCENE, "-o", out).exit_code == 0

    messages = read_view(out)
    model = load_model(task)
    objects = replay(messages, "/lira/objects", start_of(messages) + 5 * SECOND)
    frames = [f for f in model.frames if f != model.base_frame]
    for name in frames:
        entity = objects[f"object/{name}"][0]
        assert entity["frameId"] == name
        assert entity["frameLocked"] is True
        assert entity["cubes"], name
        assert [t["text"] for t in entity["texts"]] == [name]
    assert objects[f"object/{model.base_frame}"][0]["spheres"]
    # No two labels of a segment sit on each other: close ones are merged into one.
    for k in range(len(model.segments)):
        at = start_of(messages) + k * SECOND + SECOND // 2
        shown = {**replay(messages, "/lira/candidates", at)}
        labels = texts(shown) + texts(
            {f"g/{key}": value for key, value in replay(messages, "/lira/groups", at).items()}
        )
        for i, (a, _) in enumerate(labels):
            for b, _ in labels[i + 1 :]:
                # Labels side by side (within 25 cm across) are stacked at least a line apart.
                if np.linalg.norm(a[:2] - b[:2]) < 0.25:
                    assert abs(a[2] - b[2]) >= 0.03 - 1e-9, labels
    # The goal lira executes is drawn, and said to be.
    executed = replay(messages, "/lira/groups", start_of(messages) + SECOND + SECOND // 2)
    assert executed["executed"][0]["arrows"]
    assert any("the goal lira executes" in t for _, t in texts(executed))


def test_view_writes_a_layout_that_shows_every_topic_and_frames_the_scene(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    task = learned["boxes"]
    out = tmp_path / "view.mcap"

    result = lira("view", task, "--scene", BOXES_SCENE, "--demos", "-o", out)

    assert result.exit_code == 0, result.stderr
    layout_file = tmp_path / "view.layout.json"
    assert str(layout_file.name) in result.stderr
    layout = json.loads(layout_file.read_text())
    assert layout["layout"]["first"] == "3D!lira"
    panel = layout["configById"]["3D!lira"]
    scene_topics = {t for t, name, _, _ in read_view(out) if name == "foxglove.SceneUpdate"}
    assert scene_topics == {"/lira/objects", "/lira/candidates", "/lira/groups", "/lira/demos"}
    for topic in scene_topics:
        assert panel["topics"][topic] == {"visible": True}, topic
    assert panel["scene"]["transforms"]["showLabel"] is False
    model = load_model(task)
    assert panel["followTf"] == model.base_frame
    camera = panel["cameraState"]
    target = np.array(camera["targetOffset"])
    assert 0.1 < target[0] < 0.8  # the objects stand 0.3-0.7 m in front of the base
    assert camera["distance"] < 3
    assert layout["configById"]["RosOut!lira"]["topicToRender"] == "/lira/log"


def test_view_without_a_scene_draws_the_goals_as_in_the_first_demonstration(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    task = learned["stacking"]
    out = tmp_path / "view.mcap"

    result = lira("view", task, "-o", out)

    assert result.exit_code == 0, result.stderr
    messages = read_view(out)
    start = start_of(messages)
    model = load_model(task)
    first = model.demonstrations[0]
    for k, segment in enumerate(model.segments):
        poses = first.segments[k].frame_poses
        frames = dict(zip(poses, transforms_from_poses(list(poses.values())), strict=True))
        positions, _, available = project_goals(segment.candidates, frames, model.base_frame)
        drawn = arrows(replay(messages, "/lira/candidates", start + k * SECOND + SECOND // 2))
        assert len(drawn) == int(available.sum())
        for i in np.flatnonzero(available):
            assert np.abs(drawn[f"candidate{i}"] - positions[i]).max() < 1e-6
    assert not any(t == "/lira/groups" for t, *_ in messages)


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
    # 7 inches wide (a two-column figure), a row of two views per segment.
    assert root.get("width") == "504pt"
    assert float(str(root.get("height")).removesuffix("pt")) > 72 * 2.3 * len(model.segments)
    ids = [e.get("id", "") for e in root.iter()]
    assert sum(1 for i in ids if i.startswith("valid-top-")) == valid
    assert sum(1 for i in ids if i.startswith("valid-side-")) == valid
    head = png.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = struct.unpack(">II", head[16:24])
    assert width == 2100  # 300 dpi
    assert height > 300 * 2.3 * len(model.segments)


def _text_extent(annotation: Any, renderer: Any) -> Any:
    """Where a label's words are drawn, without its leader line."""
    from matplotlib.text import Text

    annotation.update_positions(renderer)
    return Text.get_window_extent(annotation, renderer)


@pytest.mark.parametrize(("name", "scene"), [("boxes", BOXES_SCENE), ("stacking", None)])
def test_plot_labels_overlap_nothing_and_every_mark_is_in_the_legend(
    learned: dict[str, Path], name: str, scene: Path | None
) -> None:
    from lira_cli.query import QuerySettings
    from lira_cli.view.content import view_content
    from lira_cli.view.plot import DPI, figure_of, pyplot

    model = load_model(learned[name])
    the_scene = load_scene(scene, RoleSpec(), None, model.parameters.max_gap) if scene else None
    content = view_content(model, the_scene, QuerySettings())
    figure = figure_of(content, name)
    try:
        renderer = figure.canvas.get_renderer()
        legend = figure.legends[0]
        explained = {t.get_text() for t in legend.get_texts()}
        assert explained >= {"frame (object or base)", "eliminated goal (label: frame, why)",
                             "valid goal (#rank: lowest spread first)"}  # fmt: skip
        if scene:
            assert "goal lira executes" in explained
            assert any("other group" in t for t in explained)
            assert any(t.get_text().startswith("Demonstration paths are drawn as recorded")
                       for t in figure.texts)  # fmt: skip
        legend_markers = {h.get_marker() for h in legend.legend_handles if hasattr(h, "get_marker")}
        eliminated = sum(1 for s in content.segments for g in s.goals if not g.valid)
        labelled = 0
        for ax in figure.axes:
            inside = ax.get_window_extent(renderer)
            boxes = [_text_extent(t, renderer) for t in ax.texts]
            for i, box in enumerate(boxes):
                assert inside.contains(box.x0, box.y0), ax.texts[i].get_text()
                assert inside.contains(box.x1, box.y1), ax.texts[i].get_text()
                for other in boxes[i + 1 :]:
                    assert not box.overlaps(other), (ax.get_title(), ax.texts[i].get_text())
            for line in ax.get_lines():
                if line.get_xdata().size and line.get_marker() not in ("None", None, ""):
                    assert line.get_marker() in legend_markers, line.get_marker()
            labelled += sum(t.get_text().count("(") for t in ax.texts if t.get_color() == "0.4")
            assert all(t.get_fontsize() >= 6 for t in ax.texts)
        assert labelled >= eliminated  # every eliminated goal named in both views (or merged)
        assert figure.get_dpi() == DPI == 300
        assert str(figure._suptitle.get_text()).startswith(f"Candidate goals of {name} (")
    finally:
        pyplot().close(figure)


def test_plot_refuses_another_format(lira: Lira, learned: dict[str, Path], tmp_path: Path) -> None:
    result = lira("plot", learned["cup"], "-o", tmp_path / "figure.jpg")

    assert result.exit_code != 0
    assert ".svg or a .png" in result.stderr


# --- lira query --view ----------------------------------------------------------


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _proposed(update: dict[str, Any]) -> list[str]:
    """The lines of the labels that name the proposed group."""
    return [
        line
        for entity in update["entities"]
        for t in entity.get("texts", [])
        for line in t["text"].splitlines()
        if line.startswith("proposed: ")
    ]


def test_query_view_shows_the_waiting_question_and_the_final_state_until_the_viewer_leaves(
    learned: dict[str, Path], tmp_path: Path
) -> None:
    from websockets.exceptions import InvalidStatus
    from websockets.sync.client import connect
    from websockets.typing import Subprotocol

    task = tmp_path / "task.json"
    task.write_text(learned["boxes"].read_text())
    port = free_port()
    process = subprocess.Popen(
        [sys.executable, "-m", "lira_cli", "query", str(task), "--scene", str(BOXES_SCENE),
         "--protocol", "jsonl", "--view", "--view-port", str(port), "--dry-run"],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
    )  # fmt: skip
    assert process.stdin is not None
    assert process.stdout is not None
    try:
        first = json.loads(process.stdout.readline())
        while first["event"] == "resolved":  # segments lira need not ask about
            first = json.loads(process.stdout.readline())
        assert first["event"] in ("ask", "rule"), first  # a rule question shows its first segment
        # A client that offers only the old name of the protocol (older Lichtblick, the
        # FoxgloveClient of @foxglove/ws-protocol) is let in under that name.
        with connect(
            f"ws://127.0.0.1:{port}", subprotocols=[Subprotocol("foxglove.websocket.v1")]
        ) as old:
            assert old.subprotocol == "foxglove.websocket.v1"
            info = json.loads(old.recv(timeout=10))
            assert info["op"] == "serverInfo"
            assert info["name"] == "lira query"
        # One that offers no Foxglove subprotocol is refused, and lira says why, in one line.
        with pytest.raises(InvalidStatus) as refused:
            connect(f"ws://127.0.0.1:{port}")
        assert refused.value.response.status_code == 400
        # Connected while the question waits: the current groups arrive at once.
        protocols = [Subprotocol("foxglove.websocket.v1"), Subprotocol("foxglove.sdk.v1")]
        with connect(f"ws://127.0.0.1:{port}", subprotocols=protocols) as ws:
            assert ws.subprotocol == "foxglove.sdk.v1"
            channels: dict[str, Any] = {}
            cls = subscribe(ws, channels, "/lira/groups", 7)
            update = next_message(ws, cls, 7)
            assert _proposed(update) == [
                "proposed: " + ", ".join("+".join(f) for f in first["group"])
            ]
            # Live, an update replaces the last one and nothing expires by the clock.
            assert update["deletions"][0]["type"] == "ALL"
            assert not any("lifetime" in e for e in update["entities"])
            event = first
            while event["event"] != "done":
                if event["event"] == "ask":
                    process.stdin.write(json.dumps({"answer": "yes"}) + "\n")
                    process.stdin.flush()
                event = json.loads(process.stdout.readline())
            # The query is over; the server still serves its final state to this viewer.
            time.sleep(0.5)  # a chance to end too early, which it must not take (a negative check)
            assert process.poll() is None
            objects = subscribe(ws, channels, "/lira/objects", 8)
            final = next_message(ws, objects, 8)
            assert any(e["id"].startswith("object/") for e in final["entities"])
        # The viewer left: lira ends.
        process.wait(timeout=20)
    finally:
        process.stdin.close()
        if process.poll() is None:
            process.kill()
    assert process.returncode == 0
    stderr = process.stderr.read() if process.stderr else ""
    assert re.search(r"view: open ws://127\.0\.0\.1:\d+", stderr)
    assert "still serving the final state to 1 viewer(s)" in stderr
    assert re.search(
        r"lira: warning: view: refused the viewer at 127\.0\.0\.1:\d+: its WebSocket handshake "
        r"offered neither the subprotocol foxglove\.sdk\.v1",
        stderr,
    )
    assert "Dropping client" not in stderr


def test_query_view_linger_serves_the_final_state_for_a_time(
    learned: dict[str, Path], tmp_path: Path
) -> None:
    task = tmp_path / "task.json"
    task.write_text(learned["boxes"].read_text())
    scene = SAMPLES / "boxes" / "scenes" / "stack_moved.json"  # no question
    began = time.monotonic()
    result = subprocess.run(
        [sys.executable, "-m", "lira_cli", "query", str(task), "--scene", str(scene),
         "--protocol", "jsonl", "--view", "--view-port", str(free_port()), "--dry-run",
         "--view-linger", "1.5"],
        input="", capture_output=True, text=True, cwd=ROOT, timeout=60, check=False,
    )  # fmt: skip

    assert result.returncode == 0, result.stderr
    assert time.monotonic() - began >= 1.5
    assert "serving the final state at ws://127.0.0.1:" in result.stderr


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


def test_the_relay_renames_only_an_offer_of_the_old_protocol_alone() -> None:
    from lira_cli.view.relay import rename_request, rename_response

    head = b"GET / HTTP/1.1\r\nHost: x\r\nSec-WebSocket-Protocol: foxglove.websocket.v1\r\n\r\n"
    renamed, changed = rename_request(head + b"rest")
    assert changed
    assert renamed == head.replace(b"foxglove.websocket.v1", b"foxglove.sdk.v1") + b"rest"
    both = (
        b"GET / HTTP/1.1\r\nsec-websocket-protocol: foxglove.websocket.v1, foxglove.sdk.v1\r\n\r\n"
    )
    assert rename_request(both) == (both, False)
    answer = b"HTTP/1.1 101 Switching Protocols\r\nsec-websocket-protocol: foxglove.sdk.v1\r\n\r\n{"
    assert rename_response(answer) == answer.replace(b"foxglove.sdk.v1", b"foxglove.websocket.v1")
