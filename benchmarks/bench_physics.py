"""The physical Panda's real-time factor at 1 kHz, against MuJoCo stepping the same model alone.

Steps ``lira_cli.robots.physics.robot.PhysicalPanda`` (the stacking sample's six boxes
on the table, the Cartesian impedance controller computing a torque every
millisecond from MuJoCo's Jacobian and bias forces) through a reach and a
push, and, in the same run, plain ``mujoco.mj_step`` of the same model with no
controller: the baseline, what the physics alone costs. Prints simulated
seconds per wall second (at least 1.0 is real time) of each, and their ratio.

Run: ``python benchmarks/bench_physics.py [--seconds 10] [--runs 3]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from lira_cli.robots.physics.robot import PhysicalPanda
from lira_cli.sim.tasks import TASKS


def controlled(seconds: float) -> float:
    """Real-time factor of the arm under control: half reaching, half pushed."""
    arm = PhysicalPanda(TASKS["stacking"].scenes["scenario_2"])
    start, down = arm.ee_pose()
    arm.set_equilibrium(start + np.array([0.1, 0.1, -0.2]), down)
    t = time.perf_counter()
    arm.run(seconds / 2)
    arm.wrench[:3] = [0.0, 10.0, 0.0]
    arm.run(seconds / 2)
    return seconds / (time.perf_counter() - t)


def physics_alone(seconds: float) -> float:
    """Real-time factor of MuJoCo stepping the same model with no controller."""
    arm = PhysicalPanda(TASKS["stacking"].scenes["scenario_2"])
    mj, model, data = arm.mj, arm.model, arm.data
    t = time.perf_counter()
    for _ in range(round(seconds / model.opt.timestep)):
        mj.mj_step(model, data)
    return seconds / (time.perf_counter() - t)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--seconds", type=float, default=10.0, help="simulated seconds a run")
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args()
    ours, alone = [], []
    for _ in range(args.runs):  # taking turns: a slow moment of the machine hits both
        ours.append(controlled(args.seconds))
        alone.append(physics_alone(args.seconds))
    best, base = max(ours), max(alone)
    print(f"1 kHz, {args.seconds:g} s simulated, best of {args.runs}")
    print(f"physical Panda under impedance control: {best:.2f}x real time")
    print(f"mujoco.mj_step alone, same model: {base:.2f}x real time")
    print(f"the controller's share: the arm runs at {best / base:.2f} of the physics' own speed")


if __name__ == "__main__":
    main()
