"""A kinesthetic demonstration on the physical Panda: the arm in gravity compensation only, a
teacher's hand leading it through a task, the gripper commanded at the ends of its moves.

The hand follows the plan a person has for the task (the kinematic
:class:`~lira_cli.sim.motion.Demonstrator`'s minimum-jerk path, their hand a few
millimetres off each time), but it acts on the arm only as a wrench at the
hand's centre point: a stiff spring and damper towards the planned pose, in
force and in torque, as a hand gripping the arm does. The controller's springs
are off (translational and rotational stiffness 0, as franka_ros labs teach),
so what is recorded is where the physics took the arm, the boxes held by
friction and set down where they fell. The recording is what ``rosbag record``
of a franka_ros lab holds (:func:`~lira_cli.sim.conventions.franka_ros1`):
``FrankaState`` (with the arm's measured joint angles) and the fingers at
30 Hz, the mocap boxes at 100 Hz, ``/tf_static``.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import cast

import numpy as np

from ...geometry.transforms import FloatArray, pq_from_transforms
from ...sim import Container, write_recording
from ...sim.conventions import franka_ros1
from ...sim.motion import SIM_RATE, Demonstrator, Timeline, translate
from ...sim.tasks import HOME, TASKS, Layout, Task
from .impedance import Gains
from .robot import PhysicalPanda

#: The gripping hand: force (N/m, N s/m) and torque (Nm/rad, Nm s/rad) spring and damper.
GRIP = (2000.0, 60.0, 20.0, 1.5)
#: Below this height (m) the hand lifts the arm straight up before it moves on.
LOW = 0.15
#: How far (m) the plan's fingers move before the teacher presses the gripper's button.
PRESS = 0.002
#: Seconds the arm settles at its first pose before the teacher takes it.
SETTLE = 1.0
#: When the recording starts (epoch s): 2026-01-01, as the sample data's.
START = 1_767_225_600.0 + 600.0


class _Leading(Demonstrator):
    """A teacher leading a physical arm: from a box just set down, the hand goes straight up
    (12 cm) before it goes for the next one, or the open fingers sweep through the stack
    just built."""

    def pick(self, name: str, grasp_in_object: FloatArray, object_width: float) -> None:
        if self.ee[2, 3] < LOW:
            self.move(translate((0.0, 0.0, 0.12)) @ self.ee, 1.0)
        super().pick(name, grasp_in_object, object_width)


def plan(task: Task, layout: Layout, seed: int, start: float, pace: float = 1.0) -> Timeline:
    """What the teacher means to do: the task's path at :data:`SIM_RATE`, no sensor noise,
    ``pace`` times as long as the robot would take (see :class:`~..motion.Demonstrator`)."""
    teacher = _Leading(start, HOME, layout, np.random.default_rng(seed), pace=pace)
    teacher.hold(0.5)
    task.perform(teacher, layout)
    teacher.hold(1.0)
    return teacher.timeline(sensor_noise=0.0)


def demonstrate(task: Task, layout: Layout, seed: int, start: float, pace: float = 1.0) -> Timeline:
    """Lead the physical arm through ``task`` on ``layout`` (at ``pace``, as :func:`plan`):
    what the arm, the fingers and the boxes did, sampled at :data:`SIM_RATE` (``joints`` the
    arm's measured angles)."""
    reference = plan(task, layout, seed, start, pace)
    panda = PhysicalPanda(layout)
    panda.set_equilibrium(*_pq(reference.ee2base[0]))
    panda.run(SETTLE)  # settle at the first pose, under the controller
    free = Gains(translational=0.0, rotational=0.0)
    panda.controller.set_gains(free)
    panda.controller.stiffness = np.zeros(6)
    steps = round(1.0 / (SIM_RATE * panda.model.opt.timestep))
    width = reference.width
    widest = narrowest = float(width[0])
    ee, widths, joints = [], [], []
    objects: dict[str, list[FloatArray]] = {name: [] for name in layout}
    for i in range(len(reference.times)):
        # The teacher presses the gripper's buttons as the plan's fingers have started to
        # close or to open (by PRESS from the widest or narrowest since the last press;
        # the plan's widths have 0.1 mm of noise), at any pace.
        if panda.finger_force is None:
            widest = max(widest, width[i])
            if width[i] < widest - PRESS:
                panda.grasp(20.0)
                narrowest = width[i]
        else:
            narrowest = min(narrowest, width[i])
            if width[i] > narrowest + PRESS:
                panda.move(0.08)
                widest = width[i]
        j = min(i + 1, len(reference.times) - 1)
        velocity = (reference.ee2base[j, :3, 3] - reference.ee2base[i, :3, 3]) * SIM_RATE
        for _ in range(steps):
            target = reference.ee2base[i]
            panda.wrench = panda.held(target[:3, 3], velocity, GRIP, target[:3, :3])
            panda.step()
        ee.append(panda.ee_matrix())
        widths.append(panda.width)
        joints.append(panda.q.copy())
        for name in layout:
            objects[name].append(panda.object_pose(name))
    return Timeline(
        reference.times,
        np.array(ee),
        np.array(widths),
        {name: np.array(poses) for name, poses in objects.items()},
        joints=np.array(joints),
    )


def _pq(transform: FloatArray) -> tuple[FloatArray, FloatArray]:
    p, q = pq_from_transforms(transform[np.newaxis])
    return p[0], q[0]


def record(
    path: Path, container: Container, seed: int = 2021, start: float = START, pace: float = 1.0
) -> Timeline:
    """A kinesthetic demonstration of the user study's scenario 1 (the stacking sample's
    layout), led at ``pace`` (:func:`plan`), written to ``path`` as a lab records one: a ROS 1
    bag (``bag``, ``bag-lz4``) of franka_ros's topics, or a ROS 2 recording (``rosbag2``,
    ``mcap``) of the arm's TF and the mocap topics."""
    task = TASKS["stacking"]
    timeline = demonstrate(task, task.demos[0], seed, start, pace)
    messages = franka_ros1(timeline) if container.startswith("bag") else task.record(timeline)
    write_recording(path, messages, container)
    return timeline


def main() -> None:
    """``python -m lira_cli.robots.physics.kinesthetic OUT``: record a kinesthetic demonstration."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument(
        "out", type=Path, help="the recording to write (.bag, .mcap, a rosbag2 folder)"
    )
    parser.add_argument(
        "--container",
        choices=["bag", "bag-lz4", "rosbag2", "mcap"],
        help="default: from the name (.bag, .mcap, else rosbag2)",
    )
    parser.add_argument("--seed", type=int, default=2021, help="the teacher's hand (default 2021)")
    parser.add_argument(
        "--pace", type=float, default=1.0,
        help="the hand takes this many times as long as the robot would (default 1; about 4.3 "
        "for the paper's two-minute demonstrations)",
    )  # fmt: skip
    args = parser.parse_args()
    if args.pace <= 0:
        parser.error(f"--pace {args.pace}: must be above 0")
    out: Path = args.out
    named = {".bag": "bag", ".mcap": "mcap"}.get(out.suffix, "rosbag2")
    container = cast("Container", args.container or named)
    if out.exists():
        parser.error(f"{out} exists; the recorders never overwrite: remove it or name another")
    timeline = record(out, container, args.seed, pace=args.pace)
    seconds = float(timeline.times[-1] - timeline.times[0])
    print(f"{out}: a kinesthetic demonstration of {seconds:.1f} s ({container})")


__all__ = ["GRIP", "demonstrate", "plan", "record"]


if __name__ == "__main__":
    main()
