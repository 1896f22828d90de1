"""The goal executed for a group of several candidates is its centre's own goal, as the
protocol proposes it and the plan records it, never the members' average."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tests.query.synthetic import candidate, scene_file, task, task_file
from tests.support import Lira, load, query_jsonl

#: Each candidate's goal, 1 cm above its frame's origin.
ABOVE = (0.0, 0.0, 0.01)


def _task_file(folder: Path, frames: str) -> Path:
    """A one-segment task with a valid candidate 1 cm above each of ``frames``."""
    return task_file(folder, task([("release", [candidate(f, ABOVE) for f in frames])]))


def test_a_proposed_group_of_two_asks_about_its_centres_goal_not_their_mean(
    tmp_path: Path, lira: Lira
) -> None:
    # a and b 1.5 cm apart: one group (D/2 = 2 cm), centred on a (first in model order);
    # their mean would be 7.5 mm from a's goal. d is far away: a second group, so a question.
    task = _task_file(tmp_path, "abd")
    scene = scene_file(tmp_path, a=(0.5, 0.0), b=(0.515, 0.0), d=(0.5, 0.4))
    plan = tmp_path / "plan.json"

    result, events = query_jsonl(
        lira, [task, "--scene", scene, "--plan", plan], [{"answer": "yes"}]
    )

    assert result.exit_code == 0, result.stderr
    ask = events[0]
    assert ask["event"] == "ask"
    assert ask["group"] == [["a"], ["b"]]
    assert np.allclose(ask["goal"]["position"], [0.5, 0.0, 0.01], rtol=0, atol=1e-9)
    resolved = next(e for e in events if e["event"] == "resolved")
    assert np.allclose(resolved["goal"]["position"], [0.5, 0.0, 0.01], rtol=0, atol=1e-9)
    written = load(plan)["segments"][0]
    assert written["asked"] is True
    assert np.allclose(written["goal"]["position"], [0.5, 0.0, 0.01], rtol=0, atol=1e-9)


def test_a_group_settled_without_a_question_executes_its_centres_goal(
    tmp_path: Path, lira: Lira
) -> None:
    # Only a and b are left, 1.5 cm apart: one group, no question, a's goal executed.
    task = _task_file(tmp_path, "ab")
    scene = scene_file(tmp_path, a=(0.5, 0.0), b=(0.515, 0.0))
    plan = tmp_path / "plan.json"

    result, events = query_jsonl(lira, [task, "--scene", scene, "--plan", plan], [])

    assert result.exit_code == 0, result.stderr
    assert [e["event"] for e in events] == ["resolved", "done"]
    resolved = events[0]
    assert resolved["asked"] is False
    assert resolved["group"] == [["a"], ["b"]]
    assert np.allclose(resolved["goal"]["position"], [0.5, 0.0, 0.01], rtol=0, atol=1e-9)
    written = load(plan)["segments"][0]
    assert written["frames"] == [["a"], ["b"]]
    assert np.allclose(written["goal"]["position"], [0.5, 0.0, 0.01], rtol=0, atol=1e-9)
