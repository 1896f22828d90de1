"""Shared helpers: simulated demonstrations written with the real writers, and the CLI in-process."""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

from lira_cli.cli import app
from lira_cli.geometry.transforms import FloatArray
from lira_cli.sim import Container, write_recording
from lira_cli.sim.conventions import Msg, franka_ros1, ros2_tf
from lira_cli.sim.motion import Teacher, Timeline, pose, translate
from lira_cli.sim.tasks import HOME, grasp_in

ROOT = Path(__file__).resolve().parents[1]
SAMPLES = ROOT / "sample_data"
REAL = ROOT.parent / "shared" / "real-recordings"
START = 1_767_225_600.0

BOX = 0.05


def box_layout(**poses: tuple[float, float, float]) -> dict[str, FloatArray]:
    """Boxes (top-centre frames) standing on the table at ``(x, y, yaw)``."""
    return {name: pose(x, y, BOX, yaw) for name, (x, y, yaw) in poses.items()}


def pick_place(
    layout: dict[str, FloatArray],
    obj: str,
    place: FloatArray,
    *,
    seed: int = 0,
    start: float = START,
    width: float = BOX,
    retreat: float = 0.0,
    tail: float = 0.5,
) -> Timeline:
    """A teacher picks ``obj`` and puts the end-effector at ``place`` to release it."""
    teacher = Teacher(start, HOME, layout, np.random.default_rng(seed))
    teacher.hold(0.5)
    teacher.pick(obj, grasp_in(0.02), width)
    teacher.place(place)
    if retreat:
        teacher.move(translate((0.0, 0.0, retreat)) @ teacher.ee)
    teacher.hold(tail)
    return teacher.timeline()


def on_top_of(layout: dict[str, FloatArray], target: str) -> FloatArray:
    """End-effector pose that puts a box held by :func:`grasp_in` onto ``target``."""
    return layout[target] @ translate((0.0, 0.0, BOX)) @ grasp_in(0.02)


Convention = Callable[[Timeline], list[Msg]]

CONVENTIONS: dict[str, Convention] = {
    "franka_ros1": franka_ros1,
    "ros2_tf": lambda tl: ros2_tf(tl, objects="tf_world"),
    "ros2_mocap": lambda tl: ros2_tf(tl, arm="fr3", objects="mocap_topics"),
    "ros2_apriltag": lambda tl: ros2_tf(tl, objects="apriltag", object_rate=15.0),
}


def write(path: Path, messages: Sequence[Msg], container: Container) -> Path:
    """Write messages with the container's real writer and return the path."""
    write_recording(path, messages, container)
    return path


class Lira:
    """The CLI in-process; every call returns click's result (exit_code, stdout, stderr)."""

    def __init__(self) -> None:
        self.runner = CliRunner()

    def __call__(self, *args: str | Path) -> Any:
        return self.runner.invoke(app, [str(a) for a in args])

    def json(self, *args: str | Path) -> Any:
        result = self(*args, "--json")
        assert result.exit_code == 0, result.stderr
        return json.loads(result.stdout)


@pytest.fixture
def lira() -> Lira:
    """Run lira in-process."""
    return Lira()


@pytest.fixture
def chdir_tmp(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """Run in an empty directory (for default output names)."""
    monkeypatch.chdir(tmp_path)
    return tmp_path


def load(path: Path) -> dict[str, Any]:
    """A task file as a dict."""
    return json.loads(path.read_text())


def segment_candidates(task: dict[str, Any], index: int) -> dict[str, tuple[str, str | None]]:
    """``{"a" or "a+b": (status, reason)}`` of one segment (1-based)."""
    segment = task["segments"][index - 1]
    return {"+".join(c["frames"]): (c["status"], c["reason"]) for c in segment["candidates"]}


def valid(task: dict[str, Any], index: int) -> list[str]:
    """Names of the valid candidates of a segment."""
    return [
        name for name, (status, _) in segment_candidates(task, index).items() if status == "valid"
    ]
