"""Ranking: variance across demonstrations eliminates the frames the goal did not follow."""

from __future__ import annotations

from pathlib import Path

from tests.support import (
    Lira,
    learn_task,
    load,
    one_box_demo,
    segment_candidates,
    three_demos,
    valid,
)


def test_three_demonstrations_leave_only_the_target_valid_for_the_place(
    tmp_path: Path, lira: Lira
) -> None:
    demos = three_demos(tmp_path)
    out = tmp_path / "task.json"

    result = lira("learn", *demos, "-o", out)

    assert result.exit_code == 0, result.stderr
    task = load(out)
    assert valid(task, 2) == ["target"]
    place = segment_candidates(task, 2)
    assert place["panda_link0"] == ("eliminated", "variance")
    assert place["left"] == ("eliminated", "variance")
    assert place["right"] == ("eliminated", "variance")
    assert place["box"] == ("eliminated", "manipulated")
    target = next(c for c in task["segments"][1]["candidates"] if c["frames"] == ["target"])
    # Three demonstrations placed within a few millimetres: a small variance, not null.
    assert 0 < target["variance"] < 1e-4
    assert target["rotation_spread"] is not None
    assert [d["source"] for d in task["demonstrations"]] == [str(p) for p in demos]
    assert all(len(d["sha256"]) == 64 for d in task["demonstrations"])


def test_variance_is_null_with_one_demonstration(tmp_path: Path, lira: Lira) -> None:
    task = learn_task(lira, one_box_demo(tmp_path / "demo.bag"), tmp_path).task

    for segment in task["segments"]:
        assert all(
            c["variance"] is None and c["rotation_spread"] is None for c in segment["candidates"]
        )
