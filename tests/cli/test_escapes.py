"""Inputs that used to hang, explode or escape as an internal error: each is one clear line now."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from tests.support import SAMPLES, Lira, assert_clean_failure, copy_task, query_jsonl

BROKEN = SAMPLES / "boxes" / "scenes" / "stack_broken.json"


def assert_one_line(stderr: str) -> None:
    assert stderr.count("lira: error:") == 1, stderr
    assert "internal error" not in stderr
    assert "Traceback" not in stderr
    assert "RuntimeWarning" not in stderr


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("[" * 100_000 + "]" * 100_000, "nested too deeply"),
        (
            '{"base_frame": "panda_link0", "frames": {"a": {"position": [1' + "0" * 5000 + "]}}}",
            "digits",
        ),
    ],
    ids=["100k nested brackets", "5000-digit integer"],
)
def test_absurd_json_in_a_scene_or_task_is_one_line(
    lira: Lira, learned: dict[str, Path], tmp_path: Path, text: str, fragment: str
) -> None:
    task = copy_task(learned["boxes"], tmp_path)
    bad = tmp_path / "bad.json"
    bad.write_text(text)

    scene = lira("query", task, "--scene", bad, "--dry-run")
    model = lira("inspect", bad)

    for result in (scene, model):
        assert result.exit_code == 1
        assert fragment in result.stderr
        assert_one_line(result.stderr)


def test_scene_poses_at_1e308_are_refused_without_a_numpy_warning(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    task = copy_task(learned["boxes"], tmp_path)
    scene = json.loads(BROKEN.read_text())
    scene["frames"]["box_green"]["position"] = [1e308, 1e308, 1e308]
    huge = tmp_path / "huge.json"
    huge.write_text(json.dumps(scene))

    result, events = query_jsonl(lira, [task, "--scene", huge, "--dry-run"], [])

    assert result.exit_code == 1
    assert "box_green" in result.stderr
    assert "beyond the 10000 m" in result.stderr
    assert_one_line(result.stderr)
    assert [e["event"] for e in events] == ["error", "done"]


def test_a_task_whose_relative_goal_is_1e308_is_refused_on_loading(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    task = copy_task(learned["boxes"], tmp_path)
    data = json.loads(task.read_text())
    data["segments"][1]["candidates"][0]["relative_goal"]["position"] = [1e308, 1e308, 1e308]
    task.write_text(json.dumps(data))

    result = lira("query", task, "--scene", BROKEN, "--dry-run", stdin="")

    assert result.exit_code == 1
    assert "segments[1].candidates[0]" in result.stderr
    assert "beyond the 10000 m" in result.stderr
    assert_one_line(result.stderr)


def test_a_push_of_1e400_is_an_invalid_answer(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    task = copy_task(learned["boxes"], tmp_path)

    result, events = query_jsonl(
        lira,
        [task, "--scene", BROKEN, "--feedback", "push", "--dry-run"],
        ['{"answer": "push", "direction": [1e400, 0, 0]}', {"answer": "yes"}],
    )

    assert result.exit_code == 0, result.stderr
    assert "invalid" in [e["event"] for e in events]
    assert events[-1]["event"] == "done"


@pytest.mark.parametrize(
    "line",
    [
        '{"answer": "push", "direction": [1' + "0" * 400 + ", 0, 0]}",
        "[" * 100_000 + "]" * 100_000,
        "[" * 40 + "]" * 40,
        '{"answer": "push", "direction": [1' + "0" * 5000 + ", 0, 0]}",
        '{"answer": "move", "position": [1e308, 1e308, 1e308]}',
        '{"answer": "yes", "x": "' + "a" * 100_000 + '"}',
    ],
    ids=[
        "400-digit integer",
        "100k nested brackets",
        "40 nested brackets",
        "5000-digit number",
        "move to 1e308",
        "100 kB line",
    ],
)
def test_an_absurd_answer_line_is_an_invalid_event_and_the_question_is_asked_again(
    lira: Lira, learned: dict[str, Path], tmp_path: Path, line: str
) -> None:
    task = copy_task(learned["boxes"], tmp_path)

    result, events = query_jsonl(
        lira, [task, "--scene", BROKEN, "--dry-run"], [line, {"answer": "yes"}]
    )

    assert result.exit_code == 0, result.stderr
    kinds = [e["event"] for e in events]
    invalid = kinds.index("invalid")
    assert kinds[invalid - 1] == kinds[invalid + 1] == "ask"
    assert events[invalid - 1] == events[invalid + 1]
    assert kinds[-1] == "done"
    assert "internal error" not in result.stderr


@pytest.mark.parametrize("protocol", ["text", "jsonl"])
def test_answer_bytes_that_are_not_utf8_are_a_malformed_answer(
    lira: Lira, learned: dict[str, Path], tmp_path: Path, protocol: str
) -> None:
    task = copy_task(learned["boxes"], tmp_path)
    yes = b'{"answer": "yes"}' if protocol == "jsonl" else b"y"

    result = lira(
        "query",
        task,
        "--scene",
        BROKEN,
        "--dry-run",
        "--protocol",
        protocol,
        stdin=b"\xff\xfe\x80\n" + yes + b"\n",
    )

    assert result.exit_code == 0, result.stderr
    assert "internal error" not in result.stderr
    if protocol == "jsonl":
        assert "invalid" in [json.loads(line)["event"] for line in result.stdout.splitlines()]


def test_symbolic_link_loops_are_named_as_such(lira: Lira, tmp_path: Path) -> None:
    one, two = tmp_path / "one.bag", tmp_path / "two.bag"
    one.symlink_to(two)
    two.symlink_to(one)

    for command in ("learn", "topics", "inspect"):
        result = lira(command, one)
        assert result.exit_code != 0
        assert "a symbolic link that leads nowhere" in result.stderr
        assert_one_line(result.stderr)


def test_names_too_long_for_the_system_are_one_line(lira: Lira, tmp_path: Path) -> None:
    long_name = tmp_path / ("a" * 300 + ".bag")
    long_path = Path("/tmp/" + "b/" * 2100 + "task.json")

    for result in (lira("learn", long_name), lira("inspect", long_path), lira("topics", long_name)):
        assert result.exit_code != 0
        assert_one_line(result.stderr)


def test_a_file_name_with_a_newline_does_not_split_the_error_line(
    lira: Lira, tmp_path: Path
) -> None:
    odd = tmp_path / "bad\nname.bag"
    odd.write_bytes(b"#ROSBAG V2.0\n")

    result = lira("learn", odd)

    assert result.exit_code != 0
    assert_one_line(result.stderr)
    first, *details = result.stderr.strip().splitlines()
    assert "bad\\nname.bag" in first
    assert all(line.startswith("  ") for line in details)  # indented detail lines only


def test_a_non_utf8_file_name_is_one_line(lira: Lira, tmp_path: Path) -> None:
    name = os.fsdecode(os.path.join(os.fsencode(tmp_path), b"\xff\xfe.bag"))
    Path(name).write_bytes(b"not a bag")

    result = lira("learn", name)

    assert result.exit_code != 0
    assert_one_line(result.stderr)


def test_a_recording_with_a_non_utf8_file_name_is_learned_with_its_name_escaped(
    lira: Lira, tmp_path: Path
) -> None:
    name = os.fsdecode(os.path.join(os.fsencode(tmp_path), b"\xff\xfe.bag"))
    Path(name).write_bytes((SAMPLES / "boxes" / "demo1.bag").read_bytes())
    out = tmp_path / "task.json"

    result = lira("learn", name, SAMPLES / "boxes" / "demo2.bag", "-o", out)

    assert result.exit_code == 0, result.stderr
    assert "internal error" not in result.stderr
    sources = [d["source"] for d in json.loads(out.read_text())["demonstrations"]]
    assert sources[0].endswith("\\xff\\xfe.bag")


def test_a_task_and_scene_with_non_utf8_names_are_queried_into_a_plan(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    folder = os.fsencode(tmp_path)
    task = Path(os.fsdecode(os.path.join(folder, b"\xfe.json")))
    task.write_text(learned["boxes"].read_text())
    scene = Path(os.fsdecode(os.path.join(folder, b"\xff.json")))
    scene.write_text(BROKEN.read_text())
    plan = tmp_path / "plan.json"

    result = lira("query", task, "--scene", scene, "--plan", plan, stdin="y\ny\n")

    assert result.exit_code == 0, result.stderr
    written = json.loads(plan.read_text())
    assert written["task"].endswith("\\xfe.json")
    assert written["scene"].endswith("\\xff.json")


def test_a_pipe_is_read_as_a_json_scene_or_task_and_refused_as_a_recording(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    import threading

    task = copy_task(learned["boxes"], tmp_path)

    def pipe(name: str, content: bytes) -> Path:
        path = tmp_path / name
        os.mkfifo(path)
        threading.Thread(target=lambda: path.write_bytes(content), daemon=True).start()
        return path

    scene = lira(
        "query", task, "--scene", pipe("scene", BROKEN.read_bytes()), "--dry-run", stdin="y\n"
    )
    shown = lira("inspect", pipe("task", task.read_bytes()))
    recording = tmp_path / "stream.bag"
    os.mkfifo(recording)
    refused = lira("learn", recording, "-o", tmp_path / "t.json")

    assert scene.exit_code == 0, scene.stderr
    # The scene read from the pipe is the broken stack: box_orange is proposed, and answered.
    assert "segment 2 (ends with release): is this the goal?" in scene.stdout
    assert "it depends on: box_orange" in scene.stdout
    assert "segment 2: resolved after asking" in scene.stdout
    assert shown.exit_code == 0, shown.stderr
    # The task read from the pipe is the task itself.
    assert shown.stdout.startswith(f"{tmp_path / 'task'}  base frame panda_link0")
    assert shown.stdout.splitlines()[1:] == lira("inspect", task).stdout.splitlines()[1:]
    assert "segment 2: ends with release" in shown.stdout
    assert_clean_failure(refused, 1, "a pipe, not a file", "save the stream to a file first")


def test_a_franka_state_whose_rotation_is_all_zeros_is_a_dropped_sample(
    lira: Lira, tmp_path: Path
) -> None:
    from tests.support import CONVENTIONS, one_box_timeline, write

    messages = CONVENTIONS["franka_ros1"](one_box_timeline())
    states = [i for i, m in enumerate(messages) if m[1] == "franka_msgs/FrankaState"]
    for i in states[10:13]:
        topic, msgtype, stamp, fields = messages[i]
        matrix = list(fields["O_T_EE"])
        for k in (0, 1, 2, 4, 5, 6, 8, 9, 10):  # the rotation, column-major
            matrix[k] = 0.0
        messages[i] = (topic, msgtype, stamp, dict(fields, O_T_EE=matrix))
    demo = write(tmp_path / "zeros.bag", messages, "bag")

    result = lira("learn", demo, "-o", tmp_path / "t.json")

    assert result.exit_code == 0, result.stderr
    assert "dropped 3 of" in result.stderr
    assert "Non-positive determinant" not in result.stderr
