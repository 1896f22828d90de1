"""lira history: the teacher's answers, and --undo N taking one back exactly."""

from __future__ import annotations

import shutil
from pathlib import Path

from tests.support import SAMPLES, Lira, copy_task, load


def test_undo_restores_the_task_as_it_was_before_the_answer(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    task = copy_task(learned["fruit"], tmp_path)
    before = load(task)
    # A copy beside the task: the listing shows the scene's path, which must not depend on
    # where the repository is checked out (a long one is cut to fit the table).
    scene = tmp_path / "crates_shuffled.json"
    shutil.copyfile(SAMPLES / "fruit" / "scenes" / "crates_shuffled.json", scene)
    assert lira("query", task, "--scene", scene, stdin="n\ny\ny\n").exit_code == 0
    answered = load(task)
    assert len(answered["history"]) == 3

    listing = lira("history", task)
    assert listing.exit_code == 0, listing.stderr
    for number in ("1", "2", "3"):
        assert f"\n{number} " in listing.stdout or listing.stdout.startswith(f"{number} ")
    assert "crates_shuffled.json" in listing.stdout

    for _ in range(3):  # the last answer first, then the others
        result = lira("history", task, "--undo", str(len(load(task)["history"])))
        assert result.exit_code == 0, result.stderr
        assert "took back answer" in result.stderr

    after = load(task)
    assert after["history"] == []
    assert after["segments"] == before["segments"]


def test_undo_of_a_middle_answer_keeps_the_others(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    task = copy_task(learned["fruit"], tmp_path)
    scene = SAMPLES / "fruit" / "scenes" / "crates_shuffled.json"
    assert lira("query", task, "--scene", scene, stdin="y\ny\n").exit_code == 0
    first, second = load(task)["history"]

    result = lira("history", task, "--undo", "1", "--json")

    assert result.exit_code == 0, result.stderr
    assert [h["number"] for h in __import__("json").loads(result.stdout)["history"]] == [1]
    task_now = load(task)
    assert task_now["history"] == [second]
    segment = task_now["segments"][first["segment"] - 1]
    valid = [c["frames"] for c in segment["candidates"] if c["status"] == "valid"]
    assert sorted(valid) == sorted([*first["eliminated"], *first["proposed"]])


def test_undo_of_an_answer_that_does_not_exist_is_a_usage_error(
    lira: Lira, learned: dict[str, Path], tmp_path: Path
) -> None:
    task = copy_task(learned["fruit"], tmp_path)
    before = task.read_bytes()

    result = lira("history", task, "--undo", "4")

    assert result.exit_code == 2
    assert "--undo 4: the task has no answers" in result.stderr
    assert task.read_bytes() == before
