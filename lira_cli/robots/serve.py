"""``python -m lira_cli.robots`` (or, as before, ``python -m lira_cli.sim.robot``): the simulated
robot served until Ctrl-C."""

from __future__ import annotations

import argparse
import functools
import json
import sys
import threading
import time
from pathlib import Path

import numpy as np

from ..geometry.transforms import FloatArray, transforms_from_pq
from ..sim.motion import translate
from ..sim.tasks import BOX, TASKS, grasp_in
from .hands import Hand, KeyboardTeacher, ScriptedTeacher
from .robot import ACTION_TOPIC, GOAL_TOPIC, SimRobot, stacking_intent


def _arguments() -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="python -m lira_cli.robots",
        description="A simulated robot behind a Foxglove WebSocket server, for lira query --robot.",
    )
    parser.add_argument(
        "--task",
        default="stacking",
        choices=sorted(TASKS),
        help="sample task whose scene to set up",
    )
    parser.add_argument(
        "--scene", default="scenario_2", help="a scene of the task (its name), or a JSON scene file"
    )
    parser.add_argument(
        "--port", type=int, default=8765, help="the server's TCP port (0: any free one)"
    )
    parser.add_argument(
        "--host",
        default="127.0.0.1",
        help="the address to listen on (0.0.0.0: every interface, for a viewer on another computer)",
    )
    parser.add_argument(
        "--ros", type=int, choices=(1, 2), default=2, help="ROS 1 (ros1) or ROS 2 (cdr) messages"
    )
    parser.add_argument(
        "--franka", action="store_true", help="also publish a franka_ros FrankaState"
    )
    parser.add_argument(
        "--hands",
        choices=("push", "move", "keyboard", "none"),
        default="none",
        help="the scripted teacher (stacking: box 1 on 2, 3 on 4, 5 on 6), or keyboard: type push +x, move X Y Z, let go",
    )
    parser.add_argument(
        "--put",
        action="append",
        default=[],
        metavar="BOX=table",
        help="the scripted teacher puts BOX where the demonstration put it, in the robot's coordinates, instead of on its box (repeatable): the proposal on the box is then wrong and corrected",
    )
    parser.add_argument(
        "--speed", type=float, default=0.3, metavar="M/S", help="how fast the arm follows a goal"
    )
    parser.add_argument(
        "--jitter", type=float, default=0.0, metavar="M", help="motion-capture noise (m)"
    )
    parser.add_argument(
        "--physics",
        action="store_true",
        help="a physical Panda (MuJoCo, pip install lira-cli[sim]) under Cartesian impedance control at 1 kHz: the hand pushes with a force, boxes are held by friction; run lira with --approach 0.1",
    )
    parser.add_argument(
        "--picture",
        type=Path,
        metavar="PNG",
        help="with --physics: when stopped, render the arm, the boxes and the last goal (green; those the teacher pushed away from, red) to this PNG",
    )
    return parser.parse_args()


def _report_pace(robot: SimRobot, physics: bool) -> None:
    """Say the real-time factor once the robot runs, and whenever it falls behind."""
    control = "physics and control at 1 kHz" if physics else "kinematic, 100 Hz"
    time.sleep(5.0)
    print(f"simulated robot: {robot.realtime_factor:.2f}x real time ({control})", flush=True)
    while True:
        time.sleep(5.0)
        if robot.realtime_factor < 0.95:
            print(
                f"simulated robot: falling behind: {robot.realtime_factor:.2f}x real time ({control}); lira's timeouts count wall-clock seconds",
                flush=True,
            )


def _put(values: list[str]) -> list[str]:
    boxes = []
    for value in values:
        box, _, where = value.partition("=")
        if where != "table" or box not in stacking_intent():
            sys.exit(f"--put {value}: give BOX=table, BOX one of {', '.join(stacking_intent())}")
        boxes.append(box)
    return boxes


def demonstrated_spot(box: str) -> FloatArray:
    """Where the end-effector released ``box`` in the stacking sample's demonstration (on
    its target box, as the demonstration's layout had it), in the base frame."""
    layout = TASKS["stacking"].demos[0]
    release = layout[stacking_intent()[box]] @ translate((0.0, 0.0, BOX)) @ grasp_in(0.02)
    return np.asarray(release[:3, 3], dtype=np.float64)


def main() -> None:
    """Serve the simulated robot until Ctrl-C."""
    args = _arguments()
    task = TASKS[args.task]
    path = Path(args.scene)
    if path.is_file():
        frames = json.loads(path.read_text(encoding="utf-8"))["frames"]
        objects = {
            n: transforms_from_pq(np.array(f["position"]), np.array(f["orientation"]))[0]
            for n, f in frames.items()
        }
    else:
        objects = task.scenes[args.scene] if args.scene in task.scenes else task.demos[0]
    keyboard = KeyboardTeacher() if args.hands == "keyboard" else None
    teacher: Hand | None = keyboard
    if args.hands in ("push", "move"):
        spots = {box: demonstrated_spot(box) for box in _put(args.put)}
        say = functools.partial(print, flush=True)
        teacher = ScriptedTeacher(stacking_intent(), args.hands, spots=spots, say=say)
    robot = SimRobot(
        objects,
        port=args.port,
        host=args.host,
        ros=args.ros,
        franka=args.franka,
        teacher=teacher,
        speed=args.speed,
        jitter=args.jitter,
        physics=args.physics,
    )
    print(
        f"simulated robot at {robot.address}; goals on {GOAL_TOPIC}, actions on {ACTION_TOPIC}; Ctrl-C stops",
        flush=True,
    )
    threading.Thread(target=_report_pace, args=(robot, args.physics), daemon=True).start()
    try:
        if keyboard is None:
            while True:
                time.sleep(0.5)
        print(keyboard.command("help"), flush=True)
        for line in sys.stdin:
            print(keyboard.command(line), flush=True)
    except KeyboardInterrupt:
        pass
    finally:
        robot.stop()
        if args.picture is not None and args.physics:
            robot.picture(args.picture)
            print(f"{args.picture}: the robot as it stopped", flush=True)
