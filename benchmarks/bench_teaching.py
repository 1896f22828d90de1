"""The paper's user study taught on the physical Panda: scenarios 2 to 4 in a row, one task.

For each feedback mode (push, move), learns the ``stacking`` sample's task afresh,
then runs ``lira query --robot --execute`` (its own process) against the
simulated robot with ``--physics --franka`` for scenarios 2, 3 and 4, the
scripted teacher meaning box 1 on 2, 3 on 4, 5 on 6. It measures what the
paper claims:

- wrong task reproductions: a box moved anywhere but on top of the box the
  teacher meant (more than 1 cm off, or tipped), as physics left it; a box
  never moved (the query stopped first) is said apart;
- the teacher's physical contact: seconds the hand's force was on the arm,
  per correction;
- the teaching time: seconds from the first goal sent to the last release, all
  three scenes, against kinesthetic teaching of the same three scenes (the
  paper's baseline: 4 demonstrations of about two minutes each).

Run: ``python benchmarks/bench_teaching.py [--modes push move]`` (needs lira-cli[sim]).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from lira_cli.sim.hands import ScriptedTeacher, Touch
from lira_cli.sim.robot import FRANKA_TOPIC, SimRobot, stacking_intent
from lira_cli.sim.serve import demonstrated_spot
from lira_cli.sim.tasks import BOX, TASKS

SAMPLE = Path(__file__).resolve().parents[1] / "sample_data" / "stacking" / "demo1.mcap"
SCENARIOS = ("scenario_2", "scenario_3", "scenario_4")
#: The paper's kinesthetic baseline: 4 demonstrations of about 2 minutes.
KINESTHETIC = 4 * 120.0


class TimedTeacher(ScriptedTeacher):
    """The scripted teacher, timing how long its hand is on the arm."""

    contact: float = 0.0

    def touch(self, t: float, *args: Any) -> Touch:
        touch = super().touch(t, *args)
        if touch.held_at is not None or np.any(touch.offset):
            self.contact += self.dt
        return touch


def placed(robot: SimRobot, scene: dict[str, Any], put: list[str]) -> tuple[list[str], list[str]]:
    """The boxes moved somewhere the teacher did not mean (on top of the box meant, 1 cm,
    upright; or, put where the demonstration put them, on the table there): wrong task
    reproductions; and the boxes never moved (the query stopped before them)."""
    wrong, left = [], []
    for top, bottom in stacking_intent().items():
        pose = robot.objects[top]
        if np.linalg.norm(pose[:3, 3] - scene[top][:3, 3]) < 0.01:
            left.append(top)
            continue
        if top in put:
            spot = demonstrated_spot(top)
            right = (
                np.linalg.norm(pose[:2, 3] - spot[:2]) <= 0.01 and abs(pose[2, 3] - BOX) <= 0.003
            )
        else:
            meant = robot.objects[bottom][:3, 3] + [0.0, 0.0, BOX]
            right = bool(np.linalg.norm(pose[:3, 3] - meant) <= 0.01)
        if not right or pose[2, 2] < 0.99:
            wrong.append(top)
    return wrong, left


def teach(mode: str, put: list[str], folder: Path) -> dict[str, Any]:
    task = folder / f"{mode}-{'-'.join(put)}.json"
    lira = [sys.executable, "-m", "lira_cli"]
    subprocess.run([*lira, "learn", str(SAMPLE), "-o", str(task)], check=True, capture_output=True)
    rows = []
    for scenario in SCENARIOS:
        spots = {box: demonstrated_spot(box) for box in put}
        teacher = TimedTeacher(stacking_intent(), mode, spots=spots)  # type: ignore[arg-type]
        scene = TASKS["stacking"].scenes[scenario]
        robot = SimRobot(
            scene, teacher=teacher, franka=True,
            force_noise=1.0, physics=True,
        )  # fmt: skip
        try:
            started = time.monotonic()
            done = subprocess.run(
                [*lira, "query", str(task), "--scene", robot.address, "--robot", robot.address,
                 "--execute", "--feedback", mode, "--protocol", "jsonl", "--ee", FRANKA_TOPIC,
                 "--approach", "0.1"],
                capture_output=True, text=True, stdin=subprocess.DEVNULL, check=False,
            )  # fmt: skip
            took = time.monotonic() - started
            events = [json.loads(line) for line in done.stdout.splitlines()]
            felt = [e for e in events if e["event"] in ("push", "moved")]
            wrong, left = placed(robot, scene, put)
            rows.append({
                "scenario": scenario, "exit": done.returncode, "seconds": took,
                "questions": events[-1].get("questions") if events else None,
                "corrections": len(felt), "contact": teacher.contact, "wrong": wrong, "left": left,
                "pace": robot.realtime_factor,
                "error": done.stderr.strip().splitlines()[-1] if done.returncode else "",
            })  # fmt: skip
        finally:
            robot.stop()
    return {"mode": mode, "put": put, "rows": rows}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--modes", nargs="+", default=["push", "move"], choices=["push", "move"])
    parser.add_argument(
        "--put", nargs="*", default=["box_5"], metavar="BOX",
        help="the teacher puts these where the demonstration put them (a correction each)",
    )  # fmt: skip
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        for mode in args.modes:
            result = teach(mode, args.put, Path(tmp))
            total = sum(r["seconds"] for r in result["rows"])
            corrections = sum(r["corrections"] for r in result["rows"])
            contact = sum(r["contact"] for r in result["rows"])
            wrongs = sum(len(r["wrong"]) for r in result["rows"])
            print(f"{mode}, the teacher putting {', '.join(args.put) or 'nothing'} elsewhere:")
            for r in result["rows"]:
                print(
                    f"  {r['scenario']}: exit {r['exit']}, {r['questions']} questions, "
                    f"{r['corrections']} corrections, {r['contact']:.1f} s of contact, "
                    f"{r['seconds']:.0f} s, {r['pace']:.2f}x real time"
                    + (f", wrongly placed: {', '.join(r['wrong'])}" if r["wrong"] else "")
                    + (f", not placed: {', '.join(r['left'])}" if r["left"] else "")
                    + (f" ({r['error']})" if r["error"] else "")
                )
            per = f"{contact / corrections:.1f} s" if corrections else "no correction needed"
            print(
                f"  wrong task reproductions: {wrongs}; contact per correction: {per}; "
                f"teaching time {total:.0f} s against {KINESTHETIC:.0f} s of kinesthetic "
                f"teaching: {total / KINESTHETIC:.2f}x"
            )


if __name__ == "__main__":
    main()
