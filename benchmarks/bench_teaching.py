"""The paper's user study taught on the physical Panda: scenarios 2 to 4 in a row, one task.

For each feedback mode (push, move), learns the ``stacking`` sample's task afresh,
then runs ``lira query --robot --execute`` (its own process) against the
simulated robot with ``--physics --franka`` for scenarios 2, 3 and 4, the
scripted teacher meaning box 1 on 2, 3 on 4, 5 on 6. It measures what the
paper claims:

- wrong task reproductions: a box released anywhere but on top of the box
  the teacher meant (more than 1 cm off, or tipped), as physics left it;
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


def wrong(robot: SimRobot) -> list[str]:
    """Boxes not on top of the box the teacher meant (1 cm, upright)."""
    out = []
    for top, bottom in stacking_intent().items():
        meant = robot.objects[bottom][:3, 3] + [0.0, 0.0, BOX]
        pose = robot.objects[top]
        if np.linalg.norm(pose[:3, 3] - meant) > 0.01 or pose[2, 2] < 0.99:
            out.append(f"{top} not on {bottom}")
    return out


def teach(mode: str, folder: Path) -> dict[str, Any]:
    task = folder / f"{mode}.json"
    lira = [sys.executable, "-m", "lira_cli"]
    subprocess.run([*lira, "learn", str(SAMPLE), "-o", str(task)], check=True, capture_output=True)
    rows = []
    for scenario in SCENARIOS:
        teacher = TimedTeacher(stacking_intent(), mode)  # type: ignore[arg-type]
        robot = SimRobot(
            TASKS["stacking"].scenes[scenario], teacher=teacher, franka=True,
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
            rows.append({
                "scenario": scenario, "exit": done.returncode, "seconds": took,
                "questions": events[-1].get("questions") if events else None,
                "corrections": len(felt), "contact": teacher.contact, "wrong": wrong(robot),
                "pace": robot.realtime_factor,
                "error": done.stderr.strip().splitlines()[-1] if done.returncode else "",
            })  # fmt: skip
        finally:
            robot.stop()
    return {"mode": mode, "rows": rows}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--modes", nargs="+", default=["push", "move"], choices=["push", "move"])
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        for mode in args.modes:
            result = teach(mode, Path(tmp))
            total = sum(r["seconds"] for r in result["rows"])
            corrections = sum(r["corrections"] for r in result["rows"])
            contact = sum(r["contact"] for r in result["rows"])
            wrongs = sum(len(r["wrong"]) for r in result["rows"])
            print(f"{mode}:")
            for r in result["rows"]:
                print(
                    f"  {r['scenario']}: exit {r['exit']}, {r['questions']} questions, "
                    f"{r['corrections']} corrections, {r['contact']:.1f} s of contact, "
                    f"{r['seconds']:.0f} s, {r['pace']:.2f}x real time"
                    + (f", wrong: {', '.join(r['wrong'])}" if r["wrong"] else "")
                    + (f" ({r['error']})" if r["error"] else "")
                )
            per = contact / corrections if corrections else 0.0
            print(
                f"  wrong task reproductions: {wrongs}; contact per correction: {per:.1f} s; "
                f"teaching time {total:.0f} s against {KINESTHETIC:.0f} s of kinesthetic "
                f"teaching: {total / KINESTHETIC:.2f}x"
            )


if __name__ == "__main__":
    main()
