"""A kinesthetic demonstration on the physical Panda, recorded as a lab records one and learned.

The arm is in gravity compensation only; the teacher's hand (a force and a torque at the
hand) leads it through the user study's scenario 1 and presses the gripper's buttons. What
is recorded is where the physics took the arm and the boxes; ``lira learn`` reads it from a
ROS 1 bag (franka_ros's topics), a rosbag2 folder and an MCAP file alike."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from lira_cli.sim import write_recording
from lira_cli.sim.conventions import franka_ros1
from lira_cli.sim.motion import Timeline
from lira_cli.sim.tasks import BOX, TASKS
from tests.support import SAMPLES, Lira, learn_task

pytest.importorskip("mujoco", reason="the physical robot needs mujoco (pip install lira-cli[sim])")

from lira_cli.robots.physics.kinesthetic import demonstrate, plan

TASK = TASKS["stacking"]


@pytest.fixture(scope="module")
def demonstration() -> Timeline:
    return demonstrate(TASK, TASK.demos[0], 2021, 1_767_226_200.0)


def test_the_hand_leads_the_arm_and_the_boxes_end_stacked(demonstration: Timeline) -> None:
    meant = plan(TASK, TASK.demos[0], 2021, 1_767_226_200.0)
    # The arm went where the hand led it, within a centimetre (a spring and a damper, not a pose).
    assert np.abs(demonstration.ee2base[:, :3, 3] - meant.ee2base[:, :3, 3]).max() < 0.01
    # The fingers held each box with the grasp's force (squeezed a little below its width).
    assert demonstration.width.min() < BOX
    layout = TASK.demos[0]
    for top, bottom in (("box_1", "box_2"), ("box_3", "box_4"), ("box_5", "box_6")):
        placed = demonstration.objects[top][-1]
        below = layout[bottom][:3, 3] + [0.0, 0.0, BOX]
        assert np.linalg.norm(placed[:3, 3] - below) < 0.01, top
        assert placed[2, 2] > np.cos(np.radians(5.0)), top  # upright
        assert (
            np.linalg.norm(demonstration.objects[bottom][-1][:3, 3] - layout[bottom][:3, 3]) < 0.003
        )
    # The joints are the arm's measured ones, and they moved.
    assert demonstration.joints is not None
    assert np.ptp(demonstration.joints, axis=0).max() > 0.3


@pytest.mark.parametrize(
    ("container", "name"), [("bag", "demo.bag"), ("rosbag2", "demo"), ("mcap", "demo.mcap")]
)
def test_lira_learns_the_kinesthetic_demonstration_as_the_sample_s(
    demonstration: Timeline, tmp_path: Path, container: str, name: str
) -> None:
    path = tmp_path / name
    messages = franka_ros1(demonstration) if container == "bag" else TASK.record(demonstration)
    write_recording(path, messages, container)  # type: ignore[arg-type]
    lira = Lira()
    (tmp_path / "ours").mkdir()
    (tmp_path / "sample").mkdir()
    learned = learn_task(lira, path, tmp_path / "ours").task
    sample = learn_task(lira, SAMPLES / "stacking" / "demo1.mcap", tmp_path / "sample").task
    assert len(learned["segments"]) == len(sample["segments"]) == 6
    for ours, theirs in zip(learned["segments"], sample["segments"], strict=True):
        assert ours["action_at_end"] == theirs["action_at_end"]
        assert [c["frames"] for c in ours["candidates"]] == [
            c["frames"] for c in theirs["candidates"]
        ]
        assert [c["status"] for c in ours["candidates"]] == [
            c["status"] for c in theirs["candidates"]
        ]


@pytest.mark.parametrize(
    "command", ["lira_cli.robots.physics.kinesthetic", "lira_cli.sim.physics.kinesthetic"]
)  # and the name the last round gave it
def test_the_recorder_runs_from_the_command_line_and_refuses_to_overwrite(
    command: str, tmp_path: Path
) -> None:
    import subprocess
    import sys

    taken = tmp_path / "demo.bag"
    taken.write_bytes(b"")
    done = subprocess.run(
        [sys.executable, "-m", command, str(taken), "--pace", "2"],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert done.returncode == 2
    assert "exists; the recorders never overwrite" in done.stderr
    assert taken.read_bytes() == b""
    bad = subprocess.run(
        [sys.executable, "-m", command, str(tmp_path / "new.bag"), "--pace", "0"],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert bad.returncode == 2
    assert "--pace 0.0: must be above 0" in bad.stderr
    assert not (tmp_path / "new.bag").exists()
