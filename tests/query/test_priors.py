"""Priors order the proposals: here, temporal consistency (the frame of the previous grasp
or release weighs twice), seen in what a query proposes first."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.query.synthetic import candidate, scene_file, task, task_file
from tests.support import Lira, query_jsonl


@pytest.mark.parametrize(
    ("released_on", "proposed_first"), [("target", "target"), ("spot", "other")]
)
def test_the_frame_of_the_previous_release_is_proposed_first_over_a_goal_nearer_its_origin(
    tmp_path: Path, lira: Lira, released_on: str, proposed_first: str
) -> None:
    # Segment 2 retreats 10 cm above target, or 9 cm above other: by the origin prior alone
    # other is likelier (exp(-4.5) > exp(-5)), but target weighs twice when segment 1
    # released on it (2 exp(-5) > exp(-4.5)).
    model = task(
        [
            ("release", [candidate(released_on, (0.0, 0.0, 0.05))]),
            (
                "none",
                [candidate("target", (0.0, 0.0, 0.10)), candidate("other", (0.0, 0.0, 0.09))],
            ),
        ]
    )
    scene = scene_file(tmp_path, target=(0.5, 0.0), other=(0.3, 0.3), spot=(0.4, -0.3))

    result, events = query_jsonl(
        lira, [task_file(tmp_path, model), "--scene", scene, "--dry-run"], [{"answer": "yes"}]
    )

    assert result.exit_code == 0, result.stderr
    assert [e["event"] for e in events] == ["resolved", "ask", "resolved", "done"]
    assert events[0]["group"] == [[released_on]]
    ask = events[1]
    assert ask["segment"] == 2
    assert ask["group"] == [[proposed_first]]
    distance = {"target": 10, "other": 9}[proposed_first]
    assert (
        ask["reason"] == f"proposed first: its goal is {distance} cm from {proposed_first}'s origin"
    )
