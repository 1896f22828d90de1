"""``python -m lira_cli.sim.robot``: the simulated robot served until Ctrl-C."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from ..geometry.transforms import transforms_from_pq
from .hands import Hand, KeyboardTeacher, ScriptedTeacher
from .robot import ACTION_TOPIC, GOAL_TOPIC, SimRobot, stacking_intent
from .tasks import TASKS


def _arguments() -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="python -m lira_cli.sim.robot",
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
        "--speed", type=float, default=0.3, metavar="M/S", help="how fast the arm follows a goal"
    )
    parser.add_argument(
        "--jitter", type=float, default=0.0, metavar="M", help="motion-capture noise (m)"
    )
    return parser.parse_args()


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
        teacher = ScriptedTeacher(stacking_intent(), args.hands)
    robot = SimRobot(
        objects,
        port=args.port,
        host=args.host,
        ros=args.ros,
        franka=args.franka,
        teacher=teacher,
        speed=args.speed,
        jitter=args.jitter,
    )
    print(
        f"simulated robot at {robot.address}; goals on {GOAL_TOPIC}, actions on {ACTION_TOPIC}; Ctrl-C stops",
        flush=True,
    )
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
