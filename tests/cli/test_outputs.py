"""Outputs are checked before any work: never over an input, a foreign file or feedback, never half-written."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.support import (
    SAMPLES,
    Lira,
    assert_clean_failure,
    copy_task,
    load,
    one_answer,
    one_box_demo,
    query_jsonl,
    sample_demos,
)


def test_a_failed_learn_leaves_an_existing_task_untouched(lira: Lira, tmp_path: Path) -> None:
    demo = one_box_demo(tmp_path / "d.bag")
    task = tmp_path / "task.json"
    assert lira("learn", demo, "-o", task).exit_code == 0
    before = task.read_bytes()
    (tmp_path / "bad.bag").write_text("nope")

    result = lira("learn", tmp_path / "bad.bag", "-o", task, "--force")

    assert result.exit_code == 1
    assert task.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.bag", "d.bag", "task.json"]


def learned_with_an_answer(lira: Lira, tmp_path: Path) -> tuple[Path, Path]:
    """A demonstration, and the task learned from it holding one answer of the teacher."""
    demo = one_box_demo(tmp_path / "d.bag")
    task = tmp_path / "task.json"
    assert lira("learn", demo, "-o", task).exit_code == 0
    data = load(task)
    data["history"] = [one_answer()]
    task.write_text(json.dumps(data))
    return demo, task


def test_learning_anew_over_feedback_needs_force(lira: Lira, tmp_path: Path) -> None:
    demo, task = learned_with_an_answer(lira, tmp_path)

    assert_clean_failure(
        lira("learn", demo, "-o", task), 2, "1 answer of the teacher", "--into", "--force"
    )
    assert len(load(task)["history"]) == 1  # refused: the answer is still there

    forced = lira("learn", demo, "-o", task, "--force")

    assert forced.exit_code == 0, forced.stderr
    anew = load(task)
    assert anew["history"] == []  # learned anew: the teacher's answer is gone
    assert all(c["reason"] != "feedback" for s in anew["segments"] for c in s["candidates"])


def test_an_output_never_overwrites_an_input_or_a_foreign_file(lira: Lira, tmp_path: Path) -> None:
    demo = one_box_demo(tmp_path / "d.mcap", "ros2_tf", "mcap", seed=0)
    before = demo.read_bytes()
    notes = tmp_path / "notes.txt"
    notes.write_text("mine")

    assert_clean_failure(lira("learn", demo, "-o", demo), 2, "would overwrite the input")
    assert_clean_failure(lira("learn", demo, "-o", demo, "--force"), 2, "would overwrite the input")
    assert_clean_failure(lira("learn", demo, "-o", notes), 2, "is not a lira task file", "--force")
    assert_clean_failure(lira("learn", demo, "-o", tmp_path), 2, "is a directory")
    assert demo.read_bytes() == before
    assert notes.read_text() == "mine"
    assert lira("learn", demo, "-o", notes, "--force").exit_code == 0


def test_an_output_in_a_missing_folder_is_a_clear_error(lira: Lira, tmp_path: Path) -> None:
    result = lira(
        "learn", SAMPLES / "cup" / "demo1.mcap", "-o", tmp_path / "no" / "such" / "task.json"
    )

    assert result.exit_code == 2
    assert "does not exist" in result.stderr
    assert "Traceback" not in result.stderr


def test_outputs_are_checked_before_any_question(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    task = copy_task(learned["boxes"], tmp_path)
    before = task.read_bytes()
    scene = SAMPLES / "boxes" / "scenes" / "stack_broken.json"

    for flags, fragment in (
        (["--plan", tmp_path / "missing" / "plan.json"], "does not exist"),
        (["--plan", task], "would overwrite the input"),
        (["--out", tmp_path / "missing" / "out.json"], "does not exist"),
        (["--grouping-distance", "nan"], "finite"),
        (["--move-tolerance", "nan"], "finite"),
    ):
        result, events = query_jsonl(lira, [task, "--scene", scene, *flags], [{"answer": "no"}])
        assert result.exit_code == 2, result.stderr
        assert fragment in result.stderr
        # No question was asked; a program sees the error and the end on stdout.
        assert [e["event"] for e in events] == ["error", "done"]
        assert fragment in events[0]["message"]
        assert task.read_bytes() == before


def test_a_missing_input_is_reported_before_the_output_is_looked_at(
    lira: Lira, tmp_path: Path
) -> None:
    demo, task = learned_with_an_answer(lira, tmp_path)

    stderr = assert_clean_failure(
        lira("learn", demo, tmp_path / "missing.bag", "-o", task), 2, "missing.bag"
    )

    assert "no such file or directory" in stderr
    assert "answers of the teacher" not in stderr


def test_learn_json_is_a_summary_for_programs(lira: Lira, tmp_path: Path) -> None:
    demo = one_box_demo(tmp_path / "d.bag")
    task = tmp_path / "task.json"

    result = lira("learn", demo, "-o", task, "--json")

    assert result.exit_code == 0, result.stderr
    summary = json.loads(result.stdout)
    model = load(task)
    assert summary["written"] == str(task)
    assert summary["frames"] == model["frames"]
    assert [s["valid"] for s in summary["segments"]] == [
        sum(1 for c in s["candidates"] if c["status"] == "valid") for s in model["segments"]
    ]
    assert "wrote" not in result.stderr


def test_the_summary_line_lists_at_most_ten_frames() -> None:
    from lira_cli.cli.options import listing

    names = [f"obj{i:03d}" for i in range(200)]

    assert listing(names) == ", ".join(names[:10]) + " ... and 190 more"
    assert listing(names[:10]) == ", ".join(names[:10])


def _with_answer(task: Path) -> None:
    data = load(task)
    data["history"] = [one_answer(proposed="box_orange", eliminated=[])]
    task.write_text(json.dumps(data))


BROKEN = SAMPLES / "boxes" / "scenes" / "stack_broken.json"


def test_query_out_over_answers_and_plan_over_a_foreign_file_need_force(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    task = copy_task(learned["boxes"], tmp_path)
    other = tmp_path / "other.json"
    other.write_text(task.read_text())
    _with_answer(other)
    notes = tmp_path / "notes.txt"
    notes.write_text("my notes")
    kept = other.read_bytes()

    out = lira("query", task, "--scene", BROKEN, "--out", other, stdin="y\n")
    plan = lira("query", task, "--scene", BROKEN, "--plan", notes, stdin="y\n")

    assert_clean_failure(out, 2, "holds 1 answer", "--force")
    assert_clean_failure(plan, 2, "is not a lira plan", "--force")
    assert other.read_bytes() == kept
    assert notes.read_text() == "my notes"
    forced = lira("query", task, "--scene", BROKEN, "--plan", notes, "--force", stdin="y\n")
    assert forced.exit_code == 0, forced.stderr
    assert load(notes)["segments"]


def test_an_output_that_is_a_symlink_is_written_through(lira: Lira, tmp_path: Path) -> None:
    demo = one_box_demo(tmp_path / "d.bag")
    real = tmp_path / "real.json"
    link = tmp_path / "link.json"
    real.write_text("an old file")
    link.symlink_to(real.name)

    assert lira("learn", demo, "-o", link, "--force").exit_code == 0

    assert link.is_symlink()
    assert load(real)["frames"]


def test_a_second_query_of_a_task_in_use_is_refused_naming_the_other_process(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    import os

    from lira_cli.model.files import locked

    task = copy_task(learned["boxes"], tmp_path)
    with locked(task):
        result = lira("query", task, "--scene", BROKEN, stdin="y\n")
        dry = lira("query", task, "--scene", BROKEN, "--dry-run", stdin="y\n")

    assert_clean_failure(result, 2, "is being queried by another lira", f"process {os.getpid()}")
    assert dry.exit_code == 0, dry.stderr
    assert lira("query", task, "--scene", BROKEN, stdin="y\n").exit_code == 0
    assert not (tmp_path / f".{task.name}.lock").exists()


@pytest.mark.parametrize(("signum", "code"), [("SIGTERM", 143), ("SIGINT", 130)])
@pytest.mark.usefixtures("ctrl_c")
def test_a_signal_while_writing_leaves_no_temporary_file_and_exits_128_plus_its_number(
    lira: Lira, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, signum: str, code: int
) -> None:
    import os
    import signal

    demo = one_box_demo(tmp_path / "d.bag")
    out = tmp_path / "task.json"
    monkeypatch.setattr(os, "fsync", lambda fd: os.kill(os.getpid(), getattr(signal, signum)))

    result = lira("learn", demo, "-o", out)

    assert result.exit_code == code
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.bag"]


def test_sigterm_stops_a_query_with_143_keeping_what_was_resolved_and_releasing_the_lock(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    import signal
    import subprocess
    import sys

    task = copy_task(learned["boxes"], tmp_path)
    command = [sys.executable, "-m", "lira_cli", "query", str(task), "--scene", str(BROKEN)]
    with subprocess.Popen(
        [*command, "--protocol", "jsonl"],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    ) as proc:
        assert proc.stdout is not None
        for line in proc.stdout:
            if json.loads(line)["event"] == "ask":
                proc.send_signal(signal.SIGTERM)
                break
        _, stderr = proc.communicate(timeout=60)

    assert proc.returncode == 143, stderr
    assert "Traceback" not in stderr
    assert load(task)["progress"][0]["segments"][0]["index"] == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["task.json"]


def test_a_failed_rename_leaves_no_temporary_file(
    lira: Lira, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import errno
    import os

    demo = one_box_demo(tmp_path / "d.bag")
    out = tmp_path / "task.json"

    def other_file_system(src: object, dst: object) -> None:
        raise OSError(errno.EXDEV, "Invalid cross-device link")

    monkeypatch.setattr(os, "replace", other_file_system)
    result = lira("learn", demo, "-o", out, "--force")

    assert_clean_failure(result, 1, f"{out}: cannot be replaced", "another file system")
    assert "nothing was changed" in result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.bag"]


def test_an_immutable_task_is_not_replaced_and_no_temporary_file_is_left(
    lira: Lira, tmp_path: Path
) -> None:
    import shutil
    import subprocess

    demo = one_box_demo(tmp_path / "d.bag")
    out = tmp_path / "task.json"
    assert lira("learn", demo, "-o", out).exit_code == 0
    before = out.read_bytes()
    if (
        shutil.which("chattr") is None
        or subprocess.run(["chattr", "+i", str(out)], capture_output=True, check=False).returncode
    ):
        pytest.skip("chattr +i is not available here (needs root and a file system that has it)")
    try:
        result = lira("learn", demo, "-o", out, "--force")
    finally:
        subprocess.run(["chattr", "-i", str(out)], check=True)

    assert_clean_failure(result, 1, f"{out}: cannot be replaced", "nothing was changed")
    assert out.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.bag", "task.json"]


def test_an_output_that_is_a_named_pipe_is_written_through_without_being_read(
    lira: Lira, tmp_path: Path
) -> None:
    import os
    import threading

    demo = one_box_demo(tmp_path / "d.bag")
    fifo = tmp_path / "out.fifo"
    os.mkfifo(fifo)
    received: list[bytes] = []
    reader = threading.Thread(target=lambda: received.append(fifo.read_bytes()), daemon=True)
    reader.start()

    result = lira("learn", demo, "-o", fifo)
    reader.join(timeout=60)

    assert result.exit_code == 0, result.stderr
    assert json.loads(received[0])["segments"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.bag", "out.fifo"]
    assert lira("learn", demo, "-o", "/dev/null").exit_code == 0


def test_queries_of_one_task_with_different_out_files_run_side_by_side(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    import os

    from lira_cli.model.files import query_lock

    task = copy_task(learned["boxes"], tmp_path)
    one, two = tmp_path / "one.json", tmp_path / "two.json"
    with query_lock(task, one, dry_run=False):  # another lira writing one.json
        beside = lira("query", task, "--scene", BROKEN, "--out", two, stdin="y\n")
        same = lira("query", task, "--scene", BROKEN, "--out", one, stdin="y\n")
        over = lira("query", task, "--scene", BROKEN, stdin="y\n")

    assert beside.exit_code == 0, beside.stderr
    assert load(two)["history"]
    assert_clean_failure(
        same, 2, f"{one} is being written by another lira (process {os.getpid()})", "another --out"
    )
    assert "--dry-run or --out" not in same.stderr
    assert over.exit_code == 0, over.stderr
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".lock")]


def test_a_plan_that_cannot_be_written_changes_no_file(
    lira: Lira, learned: dict[str, Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import errno
    import os

    task = copy_task(learned["boxes"], tmp_path)
    before = task.read_bytes()
    plan = tmp_path / "plan.json"
    real_fsync = os.fsync

    def full_disk(fd: int) -> None:
        if "plan.json" in os.readlink(f"/proc/self/fd/{fd}"):
            raise OSError(errno.ENOSPC, "No space left on device")
        real_fsync(fd)

    monkeypatch.setattr(os, "fsync", full_disk)

    result, events = query_jsonl(
        lira, [task, "--scene", BROKEN, "--plan", plan], [{"answer": "no"}, {"answer": "yes"}]
    )

    assert result.exit_code == 1
    assert "No space left on device" in result.stderr
    assert "nothing was changed" in result.stderr
    assert task.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["task.json"]
    assert [e["event"] for e in events][-2:] == ["error", "done"]


def test_dash_is_standard_output_for_outputs_and_standard_input_for_a_task(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    demo = one_box_demo(tmp_path / "d.bag")

    learned_json = lira("learn", demo, "-o", "-")
    task = copy_task(learned["boxes"], tmp_path)
    inspected = lira("inspect", "-", "--json", stdin=task.read_text())
    plan = lira("query", task, "--scene", BROKEN, "--dry-run", "--plan", "-", stdin="y\n")

    assert learned_json.exit_code == 0, learned_json.stderr
    assert json.loads(learned_json.stdout)["frames"]
    assert "standard output" in learned_json.stderr
    assert not (tmp_path / "-").exists()
    assert inspected.exit_code == 0, inspected.stderr
    assert json.loads(inspected.stdout)
    assert plan.exit_code == 0, plan.stderr
    assert json.loads(plan.stdout)["segments"]


def test_dash_cannot_be_the_task_scene_or_a_jsonl_output_of_a_query(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    task = copy_task(learned["boxes"], tmp_path)

    assert_clean_failure(lira("query", "-", "--scene", BROKEN), 2, "answers on standard input")
    assert_clean_failure(lira("query", task, "--scene", "-"), 2, "answers on standard input")
    result, events = query_jsonl(lira, [task, "--scene", BROKEN, "--plan", "-"], [])
    assert_clean_failure(result, 2, "--protocol jsonl writes its events on standard output")
    assert [e["event"] for e in events] == ["error", "done"]


def test_two_query_processes_of_one_task_with_their_own_out_both_finish(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    import subprocess
    import sys

    task = copy_task(learned["boxes"], tmp_path)
    before = task.read_bytes()

    def start(out: Path) -> subprocess.Popen[str]:
        command = [sys.executable, "-m", "lira_cli", "query", str(task), "--scene", str(BROKEN)]
        proc = subprocess.Popen(
            [*command, "--out", str(out), "--protocol", "jsonl"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        assert proc.stdout is not None
        for line in proc.stdout:  # holding its lock, waiting for the answer
            if json.loads(line)["event"] == "ask":
                break
        return proc

    one, two = tmp_path / "one.json", tmp_path / "two.json"
    first, second = start(one), start(two)
    same = lira("query", task, "--scene", BROKEN, "--out", one, stdin="y\n")
    results = [proc.communicate('{"answer": "yes"}\n', timeout=60) for proc in (first, second)]

    assert [first.returncode, second.returncode] == [0, 0], results
    assert load(one)["history"]
    assert load(two)["history"]
    assert task.read_bytes() == before
    assert_clean_failure(same, 2, f"{one} is being written by another lira (process {first.pid})")


@pytest.mark.parametrize("workers", ["1", "2"])
def test_progress_bars_are_drawn_on_a_terminal_only(tmp_path: Path, workers: str) -> None:
    demos = [str(p) for p in sample_demos("cup")]
    command = [sys.executable, "-m", "lira_cli", "learn", *demos, "-o", "t.json"]
    command += ["--workers", workers]
    environ = {k: v for k, v in os.environ.items() if k not in ("TTY_COMPATIBLE", "FORCE_COLOR")}
    piped = subprocess.run(
        command, check=False, capture_output=True, text=True, cwd=tmp_path, env=environ
    )
    terminal = subprocess.run(
        [*command, "--force"],
        check=False,
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env={**environ, "TTY_COMPATIBLE": "1"},  # rich takes the pipe for a terminal
    )
    assert piped.returncode == terminal.returncode == 0
    assert "\x1b[" not in piped.stderr  # no live display on a pipe
    assert "\x1b[" in terminal.stderr
    if workers == "1":  # read here: the bar is drawn as it goes (a worker's is too quick)
        assert "reading demo1.mcap" in terminal.stderr
