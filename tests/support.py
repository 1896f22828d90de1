"""What the tests share: simulated demonstrations written with the real writers, the CLI
in-process, and readers of what lira writes.

Fixtures live in ``tests/conftest.py``; everything here is imported by name
(``from tests.support import ...``).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from typer.testing import CliRunner, Result

from lira_cli.cli import app
from lira_cli.geometry.transforms import FloatArray
from lira_cli.model import Parameters, Pose
from lira_cli.sim import Container, write_recording
from lira_cli.sim.conventions import Msg, franka_ros1, ros2_tf
from lira_cli.sim.motion import Demonstrator, Timeline, pose, translate
from lira_cli.sim.tasks import HOME, grasp_in

ROOT = Path(__file__).resolve().parents[1]
SAMPLES = ROOT / "sample_data"
REAL = ROOT.parent / "shared" / "real-recordings"
START = 1_767_225_600.0

BOX = 0.05


# --- Simulated demonstrations -------------------------------------------------


def box_layout(**poses: tuple[float, float, float]) -> dict[str, FloatArray]:
    """Boxes (top-centre frames) standing on the table at ``(x, y, yaw)``."""
    return {name: pose(x, y, BOX, yaw) for name, (x, y, yaw) in poses.items()}


def one_box_layout() -> dict[str, FloatArray]:
    """The layout most tests use: a ``box`` to pick and a ``target`` to put it on."""
    return box_layout(box=(0.45, -0.15, 0.3), target=(0.55, 0.15, -0.2))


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
    teacher = Demonstrator(start, HOME, layout, np.random.default_rng(seed))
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


def one_box_timeline(seed: int = 1, *, tail: float = 0.5, retreat: float = 0.0) -> Timeline:
    """The box of :func:`one_box_layout` picked and put on the target."""
    layout = one_box_layout()
    return pick_place(
        layout, "box", on_top_of(layout, "target"), seed=seed, tail=tail, retreat=retreat
    )


Convention = Callable[[Timeline], list[Msg]]

CONVENTIONS: dict[str, Convention] = {
    "franka_ros1": franka_ros1,
    "ros2_tf": lambda tl: ros2_tf(tl, objects="tf_world"),
    "ros2_mocap": lambda tl: ros2_tf(tl, arm="fr3", objects="mocap_topics"),
    "ros2_apriltag": lambda tl: ros2_tf(tl, objects="apriltag", object_rate=15.0),
}


def one_box_messages(convention: str = "franka_ros1", seed: int = 1) -> list[Msg]:
    """The messages of :func:`one_box_timeline` as a real setup of ``convention`` publishes them."""
    return CONVENTIONS[convention](one_box_timeline(seed))


def write(path: Path, messages: Sequence[Msg], container: Container) -> Path:
    """Write messages with the container's real writer and return the path."""
    write_recording(path, messages, container)
    return path


def one_box_demo(
    path: Path, convention: str = "franka_ros1", container: Container = "bag", seed: int = 1
) -> Path:
    """:func:`one_box_messages` written to ``path`` in ``container``."""
    return write(path, one_box_messages(convention, seed), container)


def three_demos(folder: Path) -> list[Path]:
    """Three demonstrations (franka_ros1 bags) of putting ``box`` on ``target``.

    Every box stands somewhere else each time, so only ``target`` keeps the
    place goal still: the base, ``left`` and ``right`` do not.
    """
    rng = np.random.default_rng(7)
    paths = []
    for i in range(3):
        spots = rng.uniform([0.35, -0.3, -0.5], [0.7, 0.3, 0.5], size=(4, 3))
        layout = box_layout(
            box=triple(spots[0]),
            target=triple(spots[1]),
            left=triple(spots[2]),
            right=triple(spots[3]),
        )
        timeline = pick_place(
            layout, "box", on_top_of(layout, "target"), seed=10 + i, start=START + 100 * i
        )
        paths.append(write(folder / f"demo{i}.bag", CONVENTIONS["franka_ros1"](timeline), "bag"))
    return paths


# --- The sample data -----------------------------------------------------------


def sample_demos(name: str) -> list[Path]:
    """The demonstrations of a bundled sample task, in order."""
    return sorted(p for p in (SAMPLES / name).iterdir() if p.name.startswith("demo"))


def sample_flags(name: str) -> list[str]:
    """Flags each sample is learned with (as in sample_data/README.md)."""
    return ["--pairs"] if name == "cucumber_box" else []


def fixed_parameters(variance_tolerance: float = 0.001) -> Parameters:
    """The learning parameters of hand-built tasks: thresholds given, no pairs."""
    return Parameters(
        closed_below=None,
        open_above=None,
        width_change=0.01,
        min_dwell=0.1,
        min_displacement=0.01,
        manipulation_distance=0.02,
        variance_tolerance=variance_tolerance,
        max_gap=0.5,
        pairs=False,
    )


# --- The CLI in-process ----------------------------------------------------------


class Lira:
    """The CLI in-process; every call returns click's result (exit_code, stdout, stderr)."""

    def __init__(self) -> None:
        self.runner = CliRunner()

    def __call__(self, *args: str | Path, stdin: str | bytes | None = None) -> Result:
        """Run ``lira ARGS``, with ``stdin`` (text, or raw bytes) as its standard input."""
        return self.runner.invoke(app, [str(a) for a in args], input=stdin)

    def json(self, *args: str | Path) -> Any:
        """The ``--json`` output of a command that must succeed."""
        result = self(*args, "--json")
        assert result.exit_code == 0, result.stderr
        return json.loads(result.stdout)


class Learned(NamedTuple):
    """What a successful ``lira learn`` wrote, and what it said on stderr."""

    task: dict[str, Any]
    stderr: str


def learn_task(lira: Lira, demo: Path, folder: Path, *flags: str) -> Learned:
    """``lira learn DEMO -o FOLDER/task.json --force FLAGS``, which must succeed."""
    out = folder / "task.json"
    result = lira("learn", demo, "-o", out, "--force", *flags)
    assert result.exit_code == 0, result.stderr
    return Learned(load(out), result.stderr)


def assert_clean_failure(result: Result, code: int, *fragments: str) -> str:
    """One error line on stderr (warnings and indented details aside), ``code``, no traceback.

    Returns:
        The whole of stderr, for further checks.
    """
    stderr = result.stderr
    assert result.exit_code == code, stderr
    # Warnings may come first; then exactly one error line (detail lines are indented).
    errors = [line for line in stderr.splitlines() if line.startswith("lira: error: ")]
    assert len(errors) == 1, stderr
    assert all(line.startswith(("lira: ", "  ")) for line in stderr.splitlines()), stderr
    assert "Traceback" not in stderr
    for fragment in fragments:
        assert fragment in stderr, stderr
    return stderr


def query_jsonl(
    lira: Lira, args: Sequence[str | Path], answers: Sequence[object]
) -> tuple[Result, list[dict[str, Any]]]:
    """``lira query ARGS --protocol jsonl`` answering ``answers`` (text as is, the rest as JSON).

    Returns:
        The result and every event line it printed on stdout, parsed.
    """
    text = "".join((a if isinstance(a, str) else json.dumps(a)) + "\n" for a in answers)
    result = lira("query", *args, "--protocol", "jsonl", stdin=text)
    return result, [json.loads(line) for line in result.stdout.splitlines()]


# --- Reading what lira wrote ---------------------------------------------------------


def load(path: Path) -> dict[str, Any]:
    """A task file (or any JSON object lira wrote) as a dict."""
    data: dict[str, Any] = json.loads(path.read_text())
    return data


def copy_task(task: Path, folder: Path) -> Path:
    """A copy of ``task`` as ``folder/task.json``, to change without touching the original."""
    out = folder / "task.json"
    out.write_text(task.read_text())
    return out


def segment_candidates(task: dict[str, Any], index: int) -> dict[str, tuple[str, str | None]]:
    """``{"a" or "a+b": (status, reason)}`` of one segment (1-based)."""
    segment = task["segments"][index - 1]
    return {"+".join(c["frames"]): (c["status"], c["reason"]) for c in segment["candidates"]}


def valid(task: dict[str, Any], index: int) -> list[str]:
    """Names of the valid candidates of a segment."""
    return [
        name for name, (status, _) in segment_candidates(task, index).items() if status == "valid"
    ]


def goal_position(goal: Pose | None) -> FloatArray:
    """The position of a goal that must be there (a resolved segment's, a question's)."""
    assert goal is not None
    return np.array(goal.position, dtype=np.float64)


def triple(values: Iterable[float] | FloatArray) -> tuple[float, float, float]:
    """Three numbers as the ``(x, y, z)`` an answer or a scene takes."""
    x, y, z = (float(v) for v in values)
    return x, y, z


def one_answer(segment: int = 2, proposed: str = "panda_link0", **fields: Any) -> dict[str, Any]:
    """A history entry as a task file stores it: the teacher said no to ``proposed``."""
    entry = {
        "timestamp": "2026-12-13T00:00:00+00:00",
        "scene": "s.json",
        "segment": segment,
        "feedback": "label",
        "proposed": [[proposed]],
        "answer": {"kind": "no"},
        "eliminated": [[proposed]],
    }
    entry.update(fields)
    return entry
