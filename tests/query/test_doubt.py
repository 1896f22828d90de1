"""Noisy demonstrations: what the variance test ruled out without certainty is asked about."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.special import fdtri

from lira_cli.model import Answer, load_model
from lira_cli.query import Resolved, Scene, Session
from lira_cli.sim.motion import pose, translate
from lira_cli.sim.tasks import grasp_in
from tests.query.synthetic import candidate, scene_file, task, task_file
from tests.support import (
    BOX,
    CONVENTIONS,
    START,
    Lira,
    box_layout,
    pick_place,
    query_jsonl,
    write,
)


def tray_demos(folder: Path) -> list[Path]:
    """Two demonstrations putting ``box`` on ``tray``, 3 cm either side of the same spot.

    The plate moves between them so that, by chance, the goal relative to it
    stays the same: the plate's variance is lower than the tray's.
    """
    trays = [(0.55, 0.10), (0.62, 0.02)]
    offsets = [0.03, -0.03]
    plate = np.array([0.40, 0.28])
    paths = []
    for i, ((tx, ty), dy) in enumerate(zip(trays, offsets, strict=True)):
        shift = np.array([tx - trays[0][0], ty - trays[0][1] + dy - offsets[0]])
        px, py = plate + shift
        layout = box_layout(box=(0.45, -0.2, 0.3), tray=(tx, ty, 0.0), plate=(px, py, 0.0))
        place = layout["tray"] @ translate((0.0, dy, BOX)) @ grasp_in(0.02)
        timeline = pick_place(layout, "box", place, seed=20 + i, start=START + 100 * i)
        paths.append(write(folder / f"demo{i}.bag", CONVENTIONS["franka_ros1"](timeline), "bag"))
    return paths


def test_a_candidate_ruled_out_by_noise_is_confirmed_before_the_other_goal_runs(
    lira: Lira, tmp_path: Path
) -> None:
    task = tmp_path / "task.json"
    assert lira("learn", *tray_demos(tmp_path), "-o", task).exit_code == 0
    model = load_model(task)
    place = {"+".join(c.frames): c for c in model.segments[1].candidates}
    assert place["plate"].status == "valid"
    assert (place["tray"].status, place["tray"].reason) == ("eliminated", "variance")
    # The tray and the plate part in the new scene.
    scene = Scene(
        "new scene",
        model.base_frame,
        {
            "box": pose(0.45, -0.2, BOX, 0.3),
            "tray": pose(0.50, 0.00, BOX),
            "plate": pose(0.35, 0.35, BOX),
        },
    )

    s = Session(model, scene)
    s.start()

    assert s.pending is not None, "the plate's goal must not run without a question"
    assert s.pending.group == [["plate"]]
    assert s.pending.reason == "the demonstrations prefer plate; confirm"
    assert s.pending.groups_left == 2
    s.answer(Answer(kind="no"))
    assert s.pending is not None
    assert s.pending.group == [["tray"]]
    assert "ruled out tray by their variance" in s.pending.reason
    events = s.answer(Answer(kind="yes"))

    assert isinstance(events[0], Resolved)
    assert events[0].group == [["tray"]]
    tray = next(c for c in s.model.segments[1].candidates if c.frames == ["tray"])
    assert (tray.status, tray.reason) == ("valid", None)
    assert s.model.history[-1].restored == [["tray"]]


@pytest.mark.parametrize(
    ("beyond", "asked"), [(1 - 1e-6, True), (1 + 1e-6, False)], ids=["just-within", "just-past"]
)
def test_a_candidate_is_doubtful_up_to_the_9999th_percentile_ratio_and_no_further(
    tmp_path: Path, lira: Lira, beyond: float, asked: bool
) -> None:
    # Two demonstrations: the 99.99th percentile of F(3, 3) is 659 (from scipy, not lira).
    lowest = 1e-6
    ratio = fdtri(3, 3, 1 - 1e-4)
    model = task(
        [
            (
                "release",
                [
                    candidate("tray", (0.0, 0.0, 0.01), variance=lowest),
                    candidate(
                        "plate",
                        (0.0, 0.0, 0.01),
                        variance=lowest * ratio * beyond,
                        reason="variance",
                    ),
                ],
            )
        ],
        n_demos=2,
    )
    scene = scene_file(tmp_path, tray=(0.5, 0.0), plate=(0.3, 0.3))  # their goals part

    result, events = query_jsonl(
        lira, [task_file(tmp_path, model), "--scene", scene, "--dry-run"], [{"answer": "yes"}]
    )

    assert result.exit_code == 0, result.stderr
    if asked:
        assert [e["event"] for e in events] == ["ask", "resolved", "done"]
        assert events[0]["group"] == [["tray"]]
        assert events[0]["reason"] == "the demonstrations prefer tray; confirm"
        assert events[0]["groups_left"] == 2
    else:
        assert [e["event"] for e in events] == ["resolved", "done"]
        assert events[0]["asked"] is False
    assert events[-2]["group"] == [["tray"]]
