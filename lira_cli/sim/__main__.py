"""``python -m lira_cli.sim OUTDIR``: write the sample recordings and scenes.

Every file is a pure function of the seed, so the sample data can be made
again and checked against what ships.
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

from . import write_recording
from .tasks import TASKS, Task, scene_json

START = 1_767_225_600.0  # 2026-01-01 00:00:00 UTC


def generate(task: Task, out: Path, seed: int) -> list[Path]:
    """Write a task's demonstrations, scene files and one scene recording under ``out/task.name``."""
    folder = out / task.name
    # The writers never overwrite: start the task's folder afresh.
    shutil.rmtree(folder, ignore_errors=True)
    (folder / "scenes").mkdir(parents=True)
    written = []
    for i, layout in enumerate(task.demos, start=1):
        path = folder / f"demo{i}{task.suffix}"
        timeline = task.timeline(layout, seed + i, START + 600.0 * i)
        write_recording(path, task.record(timeline), task.container)
        written.append(path)
    for j, (name, layout) in enumerate(task.scenes.items()):
        path = folder / "scenes" / f"{name}.json"
        path.write_text(json.dumps(scene_json(task, layout), indent=2) + "\n")
        written.append(path)
        if j == 0:
            recording = folder / "scenes" / f"{name}{task.suffix}"
            timeline = task.still(layout, seed + 100 + j, START + 86_400.0)
            write_recording(recording, task.record(timeline), task.container)
            written.append(recording)
    return written


def main() -> None:
    """Command line of the generator."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("out", type=Path, help="output folder (sample_data)")
    parser.add_argument("--seed", type=int, default=2020, help="random seed (default 2020)")
    parser.add_argument("--task", choices=sorted(TASKS), action="append", help="only these tasks")
    args = parser.parse_args()
    for name in args.task or sorted(TASKS):
        for path in generate(TASKS[name], args.out, args.seed):
            size = (
                sum(p.stat().st_size for p in path.rglob("*"))
                if path.is_dir()
                else path.stat().st_size
            )
            print(f"{path}  {size / 1024:.0f} KiB")


if __name__ == "__main__":
    main()
