"""The paper's user study and random scenes taught on the physical Panda, against the paper's
kinesthetic baseline.

1. A kinesthetic demonstration of scenario 1 is recorded on the physical arm
   (:mod:`lira_cli.sim.physics.kinesthetic`) and ``lira learn`` reads it.
2. For each feedback mode (push, move), on a fresh copy of that task, ``lira query
   --robot --execute`` (its own process) runs scenarios 2, 3 and 4 in a row against the
   simulated robot with ``--physics --franka`` (force noise 1 N, a bias), the scripted
   teacher meaning box 1 on 2, 3 on 4, 5 on 6 (``--put box_5``: box 5 where the
   demonstration put it, in the robot's coordinates, instead).
3. In push mode, ``--random N`` random scenes of the six boxes, a series of their own taught
   in a row on another fresh copy of the task.

What the paper claims, measured in simulated time (the physics' clock):

- wrong task reproductions: a box moved anywhere but on top of the box the teacher
  meant (more than 1 cm off, or tipped), as physics left it; a box never moved (the
  query stopped first) is said apart;
- the teacher's contact: seconds the hand's force was above 1 N, per correction;
- the teaching time: the demonstration, then every scene's query (corrections and
  executions), against a learner that is not ambiguity-aware (the paper's baseline):
  it starts from the same demonstration, in each scene picks one of each segment's valid
  candidates at random, and after a wrong reproduction receives a full demonstration of
  that scene (as long as the kinesthetic one) and learns from it. Its execution of a
  scene takes lira's time there less lira's waits for a yes (``--answer-wait`` a
  question); its time is the mean of ``--trials`` random runs. Beside it, the teacher's
  hands-on time: demonstrations and contact (lira), demonstrations (the baseline).

Run: ``python benchmarks/bench_teaching.py [--modes push move] [--random 20]`` (needs
lira-cli[sim]; about a minute a scene).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from lira_cli.geometry.transforms import FloatArray
from lira_cli.model import load_model
from lira_cli.query import QuerySettings, Scene, Session, project_goals
from lira_cli.sim import write_recording
from lira_cli.sim.hands import ScriptedTeacher
from lira_cli.sim.physics.kinesthetic import record
from lira_cli.sim.robot import FRANKA_TOPIC, SimRobot, stacking_intent
from lira_cli.sim.serve import demonstrated_spot
from lira_cli.sim.tasks import BOX, TASKS, Layout, random_stacking
from lira_cli.study.simulate import WRONG
from lira_cli.study.teacher import TruthfulTeacher, meant_goal

TASK = TASKS["stacking"]
SCENARIOS = ("scenario_2", "scenario_3", "scenario_4")
LIRA = [sys.executable, "-m", "lira_cli"]
#: lira's flags here: goals approached from 10 cm above, reached within 1 cm (the impedance
#: controller holds some poses 6 mm off), the arm made compliant for a move, a yes after 2 s
#: untouched.
ANSWER_WAIT = 2.0
FLAGS = [
    "--ee",
    FRANKA_TOPIC,
    "--approach",
    "0.1",
    "--compliance",
    "stiffness",
    "--reach-tolerance",
    "0.01",
]


@dataclass
class Taught:
    """One scene taught: its layout, and what happened."""

    name: str
    layout: Layout
    put: list[str]
    seconds: float = 0.0
    questions: int = 0
    corrections: int = 0
    contact: list[float] | None = None
    wrong: list[str] | None = None
    left: list[str] | None = None
    exit: int = 0
    error: str = ""
    pace: float = 0.0


def placed(robot: SimRobot, layout: Layout, put: list[str]) -> tuple[list[str], list[str]]:
    """The boxes moved somewhere the teacher did not mean (on top of the box meant, 1 cm,
    upright; or, put where the demonstration put them, on the table there): wrong task
    reproductions; and the boxes never moved (the query stopped before them)."""
    wrong, left = [], []
    for top, bottom in stacking_intent().items():
        pose = robot.objects[top]
        if np.linalg.norm(pose[:3, 3] - layout[top][:3, 3]) < 0.01:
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


def teach(task: Path, mode: str, scene: Taught, pictures: Path | None = None) -> None:
    """One scene of ``task`` taught live on the physical robot (the task file learns); its
    picture at the end in ``pictures``."""
    put = scene.put
    teacher = ScriptedTeacher(
        stacking_intent(), mode,  # type: ignore[arg-type]
        spots={box: demonstrated_spot(box) for box in put}, right=0.02,
    )  # fmt: skip
    robot = SimRobot(
        scene.layout, teacher=teacher, franka=True, force_noise=1.0,
        force_bias=(1.5, -2.0, 3.0), physics=True,
    )  # fmt: skip
    try:
        started = robot.physical.panda.time
        done = subprocess.run(
            [*LIRA, "query", str(task), "--scene", robot.address, "--robot", robot.address,
             "--execute", "--feedback", mode, "--protocol", "jsonl", *FLAGS],
            capture_output=True, text=True, stdin=subprocess.DEVNULL, check=False,
        )  # fmt: skip
        scene.seconds = robot.physical.panda.time - started
        events = [json.loads(line) for line in done.stdout.splitlines()]
        scene.questions = int(events[-1].get("questions") or 0) if events else 0
        scene.corrections = sum(e["event"] in ("push", "moved") for e in events)
        scene.contact = [end - start for start, end, _ in robot.physical.contacts()]
        scene.wrong, scene.left = placed(robot, scene.layout, put)
        scene.exit, scene.pace = done.returncode, robot.slowest
        scene.error = done.stderr.strip().splitlines()[-1] if done.returncode else ""
        if pictures is not None:
            robot.picture(pictures / f"{mode}-{scene.name.replace(' ', '-')}.png")
    finally:
        robot.stop()


def _meaning(put: list[str]) -> dict[int, list[str]]:
    """What the teacher means, segment by segment (box 5 put as demonstrated: the base)."""
    meant = dict(enumerate(TASK.answer, start=1))
    if "box_5" in put:
        meant[6] = [TASK.base]
    return meant


def _poses_at(
    model: Any, layout: Layout, meant: dict[int, list[str]]
) -> list[dict[str, FloatArray]]:
    """The frames' poses at each segment of a scene executed as the teacher means."""
    scene = Scene("bench", model.base_frame, {model.base_frame: np.eye(4), **layout})
    teacher = TruthfulTeacher(meant, "label", 0.01)
    session = Session(model, scene, QuerySettings(feedback="label", rules=False))
    session.start()
    while session.pending is not None:
        session.answer(teacher.answer(session, session.pending))
    return list(session.scene_at)


def baseline(
    demo: Path, scenes: list[Taught], meant: dict[int, list[str]], demo_seconds: float,
    trials: int, folder: Path,
) -> tuple[float, float]:  # fmt: skip
    """The baseline's mean teaching time over ``trials`` runs, and its mean number of
    demonstrations (the first included)."""
    rng = np.random.default_rng(2020)
    models: dict[tuple[int, ...], Any] = {}

    def learned(given: tuple[int, ...]) -> Any:
        if given not in models:
            demos = [demo]
            for i in given:
                path = folder / f"baseline-{scenes[i].name.replace(' ', '-')}.mcap"
                if not path.exists():
                    timeline = TASK.timeline(scenes[i].layout, 3000 + i, 1_767_300_000.0 + 600 * i)
                    write_recording(path, TASK.record(timeline), "mcap")
                demos.append(path)
            out = folder / f"baseline-{id(scenes)}-{'-'.join(map(str, given)) or 'first'}.json"
            subprocess.run(
                [*LIRA, "learn", *map(str, demos), "-o", str(out), "--force"],
                check=True, capture_output=True,
            )  # fmt: skip
            models[given] = load_model(out)
        return models[given]

    times, counts = [], []
    for _ in range(trials):
        given: tuple[int, ...] = ()
        total = demo_seconds
        for i, scene in enumerate(scenes):
            model = learned(given)
            poses = _poses_at(model, scene.layout, meant)
            wrong = False
            for k, segment in enumerate(model.segments):
                goal = meant_goal(model, k + 1, meant[k + 1], poses[k])
                valid = segment.valid()
                positions, _, available = project_goals(valid, poses[k], model.base_frame)
                pick = rng.choice(np.flatnonzero(available))
                wrong |= goal is None or float(np.linalg.norm(positions[pick] - goal)) > WRONG
            total += scene.seconds - ANSWER_WAIT * (scene.questions - scene.corrections)
            if wrong:
                total += demo_seconds
                given = (*given, i)
        times.append(total)
        counts.append(1 + len(given))
    return float(np.mean(times)), float(np.mean(counts))


def report(title: str, scenes: list[Taught]) -> None:
    print(title)
    for s in scenes:
        contact = ", ".join(f"{c:.1f}" for c in s.contact or []) or "none"
        print(
            f"  {s.name}: exit {s.exit}, {s.questions} questions, {s.corrections} corrections "
            f"(contact {contact} s), {s.seconds:.0f} s, slowest {s.pace:.2f}x real time"
            + (f", wrongly placed: {', '.join(s.wrong)}" if s.wrong else "")
            + (f", not placed: {', '.join(s.left)}" if s.left else "")
            + (f" ({s.error})" if s.error else "")
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--modes", nargs="+", default=["push", "move"], choices=["push", "move"])
    parser.add_argument(
        "--put", nargs="*", default=[], metavar="BOX",
        help="the teacher puts these where the demonstration put them in the base frame (a "
        "correction in the first scene; scenario 3 has box 2 on box 5's spot)",
    )  # fmt: skip
    parser.add_argument("--random", type=int, default=20, help="random scenes in push mode")
    parser.add_argument("--trials", type=int, default=200, help="random runs of the baseline")
    parser.add_argument(
        "--pictures", type=Path, metavar="DIR", help="a PNG of each scene as it ended, here"
    )
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        demo = folder / "demo.mcap"
        timeline = record(demo, "mcap")
        demo_seconds = float(timeline.times[-1] - timeline.times[0])
        learned = folder / "task.json"
        subprocess.run(
            [*LIRA, "learn", str(demo), "-o", str(learned)], check=True, capture_output=True
        )
        print(f"kinesthetic demonstration of scenario 1: {demo_seconds:.1f} s (simulated)")
        rows = []
        series = [(mode, "user study", [Taught(n, TASK.scenes[n], args.put) for n in SCENARIOS])
                  for mode in args.modes]  # fmt: skip
        if args.random:
            # Random scenes, a series of their own from the demonstration: every box on the
            # one meant (the demonstration's spot for box 5 may be taken by another box).
            rng = np.random.default_rng(27)
            scenes = [
                Taught(f"random {i + 1}", random_stacking(rng), []) for i in range(args.random)
            ]
            series.append(("push", "random scenes", scenes))
        for mode, label, scenes in series:
            task = folder / f"{mode}-{label.replace(' ', '-')}.json"
            task.write_bytes(learned.read_bytes())
            for scene in scenes:
                teach(task, mode, scene, args.pictures)
            put = ", ".join(scenes[0].put) or "nothing"
            report(f"{mode}, {label}, the teacher putting {put} elsewhere:", scenes)
            lira = demo_seconds + sum(s.seconds for s in scenes)
            meaning = _meaning(scenes[0].put)
            base, demos = baseline(demo, scenes, meaning, demo_seconds, args.trials, folder)
            wrong = sum(len(s.wrong or []) for s in scenes)
            contact = [c for s in scenes for c in s.contact or []]
            hands = demo_seconds + sum(contact)
            rows.append(
                (mode, label, len(scenes), wrong, max(contact, default=0.0), lira, base, demos,
                 hands)
            )  # fmt: skip
        print()
        print(
            "mode | scenes | wrong reproductions | longest contact | lira (s) | baseline (s) | "
            "lira / baseline | baseline demonstrations | teacher's hands on the arm: lira, "
            "baseline (s)"
        )
        for mode, label, n, wrong, longest, lira, base, demos, hands in rows:
            print(
                f"{mode} | {label} ({n}) | {wrong} | {longest:.1f} s | {lira:.0f} | {base:.0f} | "
                f"{lira / base:.2f} | {demos:.2f} | {hands:.0f}, {demos * demo_seconds:.0f}"
            )


if __name__ == "__main__":
    main()
