"""Ranking: variance across demonstrations eliminates the frames the goal did not follow."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.special import fdtri

from lira_cli.learn.pipeline import build_segments
from lira_cli.learn.ranking import keep_ratio
from lira_cli.model import Demonstration, DemoRoles, DemoSegment, Pose
from tests.support import (
    Lira,
    fixed_parameters,
    learn_task,
    load,
    one_box_demo,
    segment_candidates,
    three_demos,
    triple,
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


# --- The F test, where it alone decides ---------------------------------------------

#: One offset pattern per number of demonstrations whose sample variance is 1.
UNIT_VARIANCE = {2: (0.0, np.sqrt(2.0)), 3: (-1.0, 0.0, 1.0)}
LOWEST = 1e-6  # m²: the best candidate's variance, a 1 mm placing error


def _placed_demos(variances: dict[str, float], n: int) -> list[Demonstration]:
    """``n`` demonstrations of one segment where the goal relative to each frame varies with
    exactly ``variances[frame]`` (m², along x); the end-effector goal itself moves 10 cm."""
    identity = (0.0, 0.0, 0.0, 1.0)
    demos = []
    for i, c in enumerate(UNIT_VARIANCE[n]):
        ee = np.array([0.5 + 0.1 * i, 0.05 * i, 0.1])
        frames = {
            name: Pose(position=triple(ee - (np.sqrt(v) * c, 0.0, 0.05)), orientation=identity)
            for name, v in variances.items()
        }
        segment = DemoSegment(
            index=1,
            start=0.0,
            end=1.0,
            action_at_end="release",
            gripper_closed=True,
            ee_goal=Pose(position=triple(ee), orientation=identity),
            frame_poses=frames,
        )
        demos.append(
            Demonstration(
                source=f"demo{i}.bag",
                sha256=f"{i:064x}",
                format="ROS1 bag",
                start_time=0.0,
                duration=1.0,
                roles=DemoRoles(ee="/ee", gripper="/gripper", frames={f: f"/{f}" for f in frames}),
                events=[],
                segments=[segment],
            )
        )
    return demos


def _ranked(variances: dict[str, float], n: int, tolerance: float) -> dict[str, tuple[str, object]]:
    """``{frame: (status, reason)}`` of the segment learned from :func:`_placed_demos`."""
    parameters = fixed_parameters(tolerance)
    demos = _placed_demos(variances, n)
    (segment,) = build_segments(demos, ["panda_link0", *variances], "panda_link0", parameters)
    found = {c.frames[0]: c for c in segment.candidates}
    for name, v in variances.items():
        assert found[name].variance == pytest.approx(v, rel=1e-6)
    return {name: (c.status, c.reason) for name, c in found.items()}


@pytest.mark.parametrize("n", [2, 3], ids=["2-demos", "3-demos"])
def test_with_no_tolerance_a_variance_up_to_the_99th_percentile_ratio_is_kept(n: int) -> None:
    # The keep ratio is 29.5 with two demonstrations, 8.5 with three; the 90th percentile
    # (5.4, 3.1) lies below "between": only the 99th percentile keeps it.
    dof = 3 * (n - 1)
    ratio = fdtri(dof, dof, 0.99)  # from scipy, not from lira: the promise, not the code
    variances = {
        "best": LOWEST,
        "between": LOWEST * (0.5 * (ratio + fdtri(dof, dof, 0.9))),
        "at": LOWEST * ratio * (1 - 1e-6),
        "past": LOWEST * ratio * (1 + 1e-6),
    }

    ranked = _ranked(variances, n, tolerance=1e-9)

    assert ranked["best"] == ("valid", None)
    assert ranked["between"] == ("valid", None)
    assert ranked["at"] == ("valid", None)
    assert ranked["past"] == ("eliminated", "variance")
    assert ranked["panda_link0"] == ("eliminated", "variance")


def test_the_keep_ratio_is_the_99th_percentile_of_the_f_distribution() -> None:
    assert keep_ratio(2) == pytest.approx(29.46, abs=0.01)
    assert keep_ratio(3) == pytest.approx(8.47, abs=0.01)


def test_the_tolerance_keeps_what_the_f_test_would_eliminate_when_the_best_is_precise() -> None:
    # A variance 100 times the lowest, but only 1e-4 m² above it: within the default tolerance.
    variances = {"best": LOWEST, "near": 100 * LOWEST, "far": LOWEST + 2e-3}

    ranked = _ranked(variances, 2, tolerance=1e-3)

    assert ranked["near"] == ("valid", None)
    assert ranked["far"] == ("eliminated", "variance")
