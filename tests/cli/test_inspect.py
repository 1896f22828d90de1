"""``lira inspect``: what was learned, per segment, for people and for programs."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.support import Lira, assert_clean_failure, copy_task


def test_inspect_shows_actions_candidates_priors_and_reasons(
    lira: Lira, learned: dict[str, Path]
) -> None:
    result = lira("inspect", learned["boxes"])

    assert result.exit_code == 0, result.stderr
    out = result.stdout
    assert "base frame panda_link0" in out
    assert "segment 1: ends with grasp" in out
    assert "prior manipulation-prior: the grasp is of box_black, carried in segment 2" in out
    assert "segment 2: ends with release" in out
    assert "prior manipulated: box_black moved with the closed gripper" in out
    assert "eliminated (variance): panda_link0" in out
    assert "eliminated (manipulated): box_black" in out
    assert "box_green" in out
    assert "box_orange" in out


def test_inspect_json_summarises_each_segment(lira: Lira, learned: dict[str, Path]) -> None:
    summary = lira.json("inspect", learned["boxes"])

    assert summary["base_frame"] == "panda_link0"
    first, second = summary["segments"]
    assert first["resolved"] is True
    assert [c["name"] for c in first["valid"]] == ["box_black"]
    assert [p["name"] for p in first["priors"]] == ["manipulation-prior"]
    assert second["resolved"] is False
    assert [c["name"] for c in second["valid"]] == ["box_green", "box_orange"]
    assert {c["name"]: c["reason"] for c in second["eliminated"]} == {
        "panda_link0": "variance",
        "box_black": "manipulated",
    }
    assert summary["history"] == []


def test_inspect_defaults_to_task_json(
    lira: Lira, learned: dict[str, Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    copy_task(learned["boxes"], tmp_path)
    monkeypatch.chdir(tmp_path)

    result = lira("inspect")

    assert result.exit_code == 0, result.stderr
    assert result.stdout.startswith("task.json  base frame panda_link0, 2 demonstrations")
    assert "segment 2: ends with release" in result.stdout
    assert "eliminated (manipulated): box_black" in result.stdout
    assert result.stdout == lira("inspect", "task.json").stdout
    (tmp_path / "task.json").unlink()
    assert_clean_failure(lira("inspect"), 2, "task.json: no such task file", "lira learn")


def test_inspect_shows_units_orientations_and_spreads_in_mm(
    lira: Lira, learned: dict[str, Path]
) -> None:
    import math

    from lira_cli.model import load_model

    out = lira("inspect", learned["boxes"]).stdout
    model = load_model(learned["boxes"])
    box = next(c for c in model.segments[0].candidates if c.status == "valid")

    for header in (
        "goal in frame x y z (m)",
        "orientation r p y (°)",
        "spread (mm)",
        "rot. spread (°)",
    ):
        assert header in out
    assert "mean duration" in out
    assert f"{1000 * math.sqrt(box.variance or 0):.1f}" in out
    assert f"{math.degrees(box.rotation_spread or 0):.1f}" in out
