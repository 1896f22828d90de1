"""Learning and querying with many frames, and starting the command, against baselines in one run.

Every figure is a ratio (or a peak) measured in the same run on the same files:

1. ``lira learn --pairs`` of two demonstrations with 200 candidate frames
   (19,900 pairs a segment) against ``lira learn`` of the same files without
   pairs: wall time and peak RSS of each process.
2. One ``lira query`` step with about 20,000 valid candidates (one
   demonstration with pairs, every object moved in the scene): the time to
   make the session (it reads every segment's candidates into arrays), to
   open the first question (median of five sessions; this settles the first
   segment, opens the second and looks ahead for a rule question), the
   median of 20 answers and the peak traced memory of the session. As in
   ``lira query``, the garbage collector is frozen once the task is loaded.
3. ``lira view`` of the pairs task against ``lira inspect --json`` of it.
4. ``lira --help`` against ``python -c "import numpy"``.

lira's modules are compiled to bytecode first, as an installation does.

Run: ``python benchmarks/bench_scale.py [--frames N] [--runs R]``.
"""

from __future__ import annotations

import argparse
import gc
import statistics
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np

import lira_cli
from lira_cli.model import Answer, load_model, transforms_from_poses
from lira_cli.query import Scene, Session
from lira_cli.sim import write_recording
from lira_cli.sim.conventions import ros2_tf
from lira_cli.sim.motion import Demonstrator, pose, translate
from lira_cli.sim.tasks import HOME, grasp_in

START = 1_767_225_600.0


def make_demos(folder: Path, frames: int) -> list[Path]:
    """Two demonstrations of putting ``box`` on ``target`` among ``frames`` other objects."""
    rng = np.random.default_rng(5)
    paths = []
    for d in range(2):
        spots = rng.uniform([0.3, -0.4, -1.0], [0.75, 0.4, 1.0], size=(frames, 3))
        layout = {f"obj{i:03d}": pose(x, y, 0.05, yaw) for i, (x, y, yaw) in enumerate(spots)}
        layout["box"] = pose(0.45, -0.2 + 0.05 * d, 0.05, 0.3)
        layout["target"] = pose(0.6, 0.2 - 0.1 * d, 0.05, 0.0)
        teacher = Demonstrator(START + 100 * d, HOME, layout, np.random.default_rng(d))
        teacher.hold(0.5)
        teacher.pick("box", grasp_in(0.02), 0.05)
        teacher.place(layout["target"] @ translate((0.0, 0.0, 0.05)) @ grasp_in(0.02))
        teacher.hold(0.5)
        path = folder / f"demo{d}.mcap"
        write_recording(
            path, ros2_tf(teacher.timeline(), objects="tf_world", object_rate=5.0), "mcap"
        )
        paths.append(path)
    return paths


#: Runs a command and prints its peak RSS (KB). Forked from this small process, the child's
#: peak is its own, not this benchmark's (a fork first counts the parent's pages).
PEAK = (
    "import resource, subprocess, sys; "
    "subprocess.run(sys.argv[1:], check=True, capture_output=True); "
    "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)"
)


def run_process(args: list[str]) -> tuple[float, float]:
    """Wall time (s) and peak RSS (MB) of a command, each measured in its own run."""
    start = time.perf_counter()
    subprocess.run(args, check=True, capture_output=True)
    wall = time.perf_counter() - start
    peak = subprocess.run(
        [sys.executable, "-c", PEAK, *args], check=True, capture_output=True, text=True
    )
    return wall, int(peak.stdout.strip()) / 1024


def lira(*args: str) -> list[str]:
    return [sys.executable, "-m", "lira_cli", *args]


def _moved_scene(task: Path) -> tuple[object, Scene]:
    model = load_model(task)
    rng = np.random.default_rng(1)
    first = model.demonstrations[0].segments[0].frame_poses
    poses = {}
    for name, p in first.items():
        moved = transforms_from_poses([p])[0]
        moved[:2, 3] += rng.uniform(-0.1, 0.1, 2)
        poses[name] = moved
    return model, Scene("every object moved", model.base_frame, poses)


def _answers(task: Path, steps: int) -> tuple[float, float, list[float]]:
    """Seconds to make a session and to open its first question, and each answer's."""
    model, scene = _moved_scene(task)
    gc.freeze()  # as lira query does once the task is loaded
    start = time.perf_counter()
    session = Session(model, scene)  # type: ignore[arg-type]
    made = time.perf_counter() - start
    start = time.perf_counter()
    session.start()
    opened = time.perf_counter() - start
    times = []
    for _ in range(steps):
        if session.pending is None:
            break
        start = time.perf_counter()
        session.answer(Answer(kind="no"))
        times.append(time.perf_counter() - start)
    gc.unfreeze()
    return made, opened, times


def yes_answer(task: Path) -> float:
    """Seconds a yes takes after three noes (the goals near the one accepted are kept)."""
    model, scene = _moved_scene(task)
    gc.freeze()
    session = Session(model, scene)  # type: ignore[arg-type]
    session.start()
    for _ in range(3):
        if session.pending is not None:
            session.answer(Answer(kind="no"))
    start = time.perf_counter()
    if session.pending is not None:
        session.answer(Answer(kind="yes"))
    took = time.perf_counter() - start
    gc.unfreeze()
    return took


def query_steps(task: Path, steps: int) -> tuple[float, float, float, float, float, int]:
    """Median seconds to make a session and to open its first question (five sessions),
    median and max seconds an answer takes, peak traced MB of a session, valid candidates."""
    runs = [_answers(task, steps) for _ in range(5)]  # timed without tracing
    made = statistics.median(r[0] for r in runs)
    opened = statistics.median(r[1] for r in runs)
    times = runs[0][2]
    tracemalloc.start()
    _answers(task, steps)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    model = load_model(task)
    valid = max(len(s.valid()) for s in model.segments)
    return made, opened, statistics.median(times), max(times), peak / 1e6, valid


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--frames", type=int, default=198, help="objects besides box and target")
    parser.add_argument("--runs", type=int, default=3, help="repetitions of each timing")
    args = parser.parse_args()
    # As installed: lira's modules compiled once (numpy's are, by pip).
    subprocess.run(
        [sys.executable, "-m", "compileall", "-q", str(Path(lira_cli.__file__).parent)], check=True
    )
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        demos = [str(p) for p in make_demos(folder, args.frames)]
        plain = [
            run_process(lira("learn", *demos, "-o", str(folder / "a.json"), "--force"))
            for _ in range(args.runs)
        ]
        pairs = [
            run_process(lira("learn", *demos, "-o", str(folder / "p.json"), "--pairs", "--force"))
            for _ in range(args.runs)
        ]
        t_plain = min(t for t, _ in plain)
        t_pairs = min(t for t, _ in pairs)
        size = (folder / "p.json").stat().st_size / 1e6
        print(f"learn, {args.frames + 2} frames, 2 demonstrations")
        print(f"  without pairs  {t_plain:6.2f} s  peak RSS {max(m for _, m in plain):6.0f} MB")
        print(
            f"  with --pairs   {t_pairs:6.2f} s  peak RSS {max(m for _, m in pairs):6.0f} MB  task {size:.0f} MB"
        )
        print(f"  ratio          {t_pairs / t_plain:6.2f}x")
        task = str(folder / "p.json")
        inspect = min(run_process(lira("inspect", task, "--json"))[0] for _ in range(args.runs))
        view = [
            run_process(lira("view", task, "-o", str(folder / "v.mcap"))) for _ in range(args.runs)
        ]
        t_view = min(t for t, _ in view)
        print("view of that task with pairs")
        print(
            f"  lira view      {t_view:6.2f} s  peak RSS {max(m for _, m in view):6.0f} MB   "
            f"lira inspect --json {inspect:.2f} s   ratio {t_view / inspect:.2f}x"
        )
        subprocess.run(
            lira("learn", demos[0], "-o", str(folder / "one.json"), "--pairs", "--force"),
            check=True,
            capture_output=True,
        )
        made, opened, median, slowest, peak, valid = query_steps(folder / "one.json", 20)
        print(f"query, one demonstration with pairs ({valid} valid candidates a segment)")
        print(f"  make a session {1000 * made:6.0f} ms (reads the candidates into arrays)")
        print(
            f"  open a segment {1000 * opened:6.0f} ms (the first question: settles segment 1, "
            "opens segment 2, looks ahead for a rule)"
        )
        print(
            f"  one answer     {1000 * median:6.1f} ms median of 20, {1000 * slowest:.0f} ms max, "
            f"peak traced {peak:.0f} MB"
        )
        print(
            f"  a yes          {1000 * yes_answer(folder / 'one.json'):6.0f} ms (after three noes)"
        )
    numpy_start = min(
        run_process([sys.executable, "-c", "import numpy"])[0] for _ in range(args.runs)
    )
    help_start = min(run_process(lira("--help"))[0] for _ in range(args.runs))
    print("start")
    print(
        f"  lira --help    {help_start:6.2f} s   python -c 'import numpy' {numpy_start:.2f} s   ratio {help_start / numpy_start:.1f}x"
    )


if __name__ == "__main__":
    main()
