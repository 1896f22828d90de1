"""Scenes: read from a JSON file or a recording, and checked against the task."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from lira_cli.demo.roles import RoleSpec
from lira_cli.errors import SceneError, UsageError
from lira_cli.model import load_model
from lira_cli.query import Scene, Session, load_scene
from lira_cli.query.scene import check_scene
from tests.query.teacher import scene_file
from tests.support import SAMPLES, Lira, copy_task, query_jsonl


def test_a_scene_recording_and_at(lira: Lira, learned: dict[str, Path], tmp_path: Path) -> None:
    task = copy_task(learned["boxes"], tmp_path)
    recording = SAMPLES / "boxes" / "scenes" / "stack_moved.bag"

    result, events = query_jsonl(lira, [task, "--scene", recording, "--at", "0.5"], [])

    assert result.exit_code == 0, result.stderr
    assert [e["event"] for e in events] == ["resolved", "resolved", "done"]
    assert events[-1] == {"event": "done", "questions": 0, "written": None}
    result = lira("query", task, "--scene", recording, "--at", "99")
    assert result.exit_code == 2
    assert "outside the recording" in result.stderr


def test_missing_scene_frames_are_a_warning_until_a_segment_has_none(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    task = copy_task(learned["boxes"], tmp_path)
    full = json.loads((SAMPLES / "boxes" / "scenes" / "stack_broken.json").read_text())
    without_green = dict(
        full,
        frames={k: v for k, v in full["frames"].items() if k != "box_green"}
        | {"lamp": full["frames"]["box_green"]},
    )
    scene = tmp_path / "scene.json"
    scene.write_text(json.dumps(without_green))

    result, events = query_jsonl(lira, [task, "--scene", scene], [])
    assert result.exit_code == 0, result.stderr
    assert "box_green are not in the scene" in result.stderr
    assert "lamp are not in the task; ignored" in result.stderr
    assert [e["event"] for e in events] == [
        "resolved",
        "resolved",
        "done",
    ]  # only box_orange was left

    without_black = dict(full, frames={k: v for k, v in full["frames"].items() if k != "box_black"})
    scene.write_text(json.dumps(without_black))
    result = lira("query", task, "--scene", scene, "--protocol", "jsonl")
    assert result.exit_code == 1
    assert "segment 1 has no valid candidate in this scene" in result.stderr


@pytest.mark.parametrize(
    ("content", "fragment"),
    [
        ("{not json", "not valid JSON"),
        (json.dumps({"frames": {}}), "base_frame"),
        (
            json.dumps(
                {
                    "base_frame": "panda_link0",
                    "frames": {"box_black": {"position": [0, 0], "orientation": [0, 0, 0, 1]}},
                }
            ),
            "frames.box_black.position",
        ),
        (
            json.dumps(
                {
                    "base_frame": "panda_link0",
                    "frames": {"lamp": {"position": [0, 0, 0], "orientation": [0, 0, 0, 1]}},
                }
            ),
            "names none of the task's frames",
        ),
        (
            json.dumps(
                {
                    "base_frame": "world",
                    "frames": {"box_black": {"position": [0, 0, 0], "orientation": [0, 0, 0, 1]}},
                }
            ),
            "in 'world' but the task is in 'panda_link0'",
        ),
        (
            json.dumps(
                {
                    "base_frame": "panda_link0",
                    "frames": {"box_black": {"position": [0, 0, 0], "orientation": [0, 0, 0, 0]}},
                }
            ),
            "not all zeros",
        ),
    ],
)
def test_bad_scenes(
    lira: Lira, learned: dict[str, Path], tmp_path: Path, content: str, fragment: str
) -> None:
    task = copy_task(learned["boxes"], tmp_path)
    before = task.read_bytes()
    scene = tmp_path / "scene.json"
    scene.write_text(content)

    result = lira("query", task, "--scene", scene)

    assert result.exit_code == 1
    assert fragment in result.stderr
    assert "Traceback" not in result.stderr
    assert task.read_bytes() == before


def test_a_base_pose_in_a_scene_is_ignored_with_a_note(
    learned: dict[str, Path], tmp_path: Path
) -> None:
    data = json.loads((SAMPLES / "boxes" / "scenes" / "stack_broken.json").read_text())
    data["frames"]["panda_link0"] = {"position": [1.0, 0.0, 0.0], "orientation": [0, 0, 0, 1]}
    scene = tmp_path / "scene.json"
    scene.write_text(json.dumps(data))

    s = Session(load_model(learned["boxes"]), load_scene(scene, RoleSpec()))

    assert any("base frame panda_link0 is ignored" in n for n in s.notes)


# --- Reading and checking a scene on its own -------------------------------------


def test_a_json_scene_gives_each_frame_its_pose_in_the_base_frame() -> None:
    path = scene_file("boxes", "stack_broken")
    data = json.loads(path.read_text())

    scene = load_scene(path, RoleSpec())

    assert scene.source == str(path)
    assert scene.base_frame == "panda_link0"
    assert sorted(scene.frames) == sorted(data["frames"])
    green = scene.frames["box_green"]
    assert green[:3, 3].tolist() == data["frames"]["box_green"]["position"]
    assert np.allclose(green[:3, :3], np.eye(3))
    assert scene.notes == []


def test_a_json_scene_with_bad_fields_is_a_scene_error_with_one_line_per_field(
    tmp_path: Path,
) -> None:
    path = tmp_path / "scene.json"
    path.write_text(
        json.dumps(
            {
                "base_frame": "panda_link0",
                "frames": {
                    "box_black": {"position": [0, 0], "orientation": [0, 0, 0, 0]},
                    "lamp": {"position": [0, 0, "x"], "orientation": [0, 0, 0, 1]},
                },
            }
        )
    )

    with pytest.raises(SceneError) as refused:
        load_scene(path, RoleSpec())

    assert refused.value.message == (
        f"{path}: not a valid scene file (3 errors); see schemas/scene.schema.json"
    )
    fields = [line.partition(": ")[0] for line in refused.value.details]
    assert fields == [
        "frames.box_black.position[2]",
        "frames.box_black.orientation",
        "frames.lamp.position[2]",
    ]
    assert "not all zeros" in refused.value.details[1]


def test_a_quaternion_that_is_not_unit_is_normalised_with_a_note(tmp_path: Path) -> None:
    path = tmp_path / "scene.json"
    pose = {"position": [0.5, 0.0, 0.1], "orientation": [0, 0, 0, 2]}
    path.write_text(json.dumps({"base_frame": "panda_link0", "frames": {"box_black": pose}}))

    scene = load_scene(path, RoleSpec())

    assert np.allclose(scene.frames["box_black"][:3, :3], np.eye(3))
    assert scene.notes == [f"{path}: frame 'box_black': normalised its quaternion (norm 2)"]


def test_a_missing_scene_or_at_with_a_json_scene_is_a_usage_error(tmp_path: Path) -> None:
    with pytest.raises(UsageError, match="no such scene file or recording"):
        load_scene(tmp_path / "nowhere.json", RoleSpec())
    with pytest.raises(UsageError, match="`at` applies to a recording"):
        load_scene(scene_file("boxes", "stack_broken"), RoleSpec(), at=1.0)


def test_check_scene_refuses_a_scene_in_another_base_frame(learned: dict[str, Path]) -> None:
    model = load_model(learned["boxes"])
    scene = Scene("s.json", "world", {"box_black": np.eye(4)})

    with pytest.raises(SceneError) as refused:
        check_scene(scene, model)

    assert str(refused.value) == (
        "s.json: the scene is in 'world' but the task is in 'panda_link0'; "
        "give the poses in panda_link0"
    )


def test_check_scene_keeps_the_task_frames_and_says_what_is_missing_or_unknown(
    learned: dict[str, Path],
) -> None:
    model = load_model(learned["boxes"])
    lamp = np.eye(4)
    lamp[0, 3] = 1.0
    scene = Scene("s.json", "panda_link0", {"box_black": np.eye(4), "lamp": lamp})

    poses, warnings, remarks = check_scene(scene, model)

    assert list(poses) == ["box_black"]
    assert warnings == [
        "s.json: frames box_green, box_orange are not in the scene; candidates that depend on "
        "them are not used here (they stay valid in the task)"
    ]
    assert remarks == ["s.json: scene frames lamp are not in the task; ignored"]
    with pytest.raises(SceneError, match="names none of the task's frames"):
        check_scene(Scene("s.json", "panda_link0", {"lamp": lamp}), model)
