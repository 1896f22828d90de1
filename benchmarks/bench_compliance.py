"""Moving the physical Panda 10 cm in move mode: the teacher's hand force, by how the arm is
let go, against the arm left stiff (the baseline, in the same run).

The arm holds a goal under franka_ros's Cartesian impedance law (400 N/m, its 0.2 s filter
on the equilibrium and on the stiffness); the scripted teacher's hand (:mod:`lira_cli.robots.hands`,
a spring of :data:`~lira_cli.robots.physics.arm.HAND_STIFFNESS` that speeds up to 0.2 m/s as a
hand does) drags it 10 cm sideways to the place it means, holds it there, and lets go once
that place is the goal. What lira does is modelled as lira does it on a robot, from the
end-effector pose and the force estimate at FrankaState's 30 Hz, 40 ms late (the estimate
with a (1.5, -2, 3) N bias and 1 N of noise): once the hand has kept the arm
``--push-distance`` (1.5 cm) off its goal for ``--push-time`` (0.15 s), or the estimate has
stayed 3 N off its reading at rest for 0.15 s with the arm given way out of the reach
tolerance (``lira_cli.live.feel.leaning``, ``FeelSettings.lean_force``), it sends the
measured pose as the equilibrium (``--compliance follow``) and, with ``--compliance
stiffness``, ``comply`` (the stiffness to 0 through the controller's filter); when the arm
has rested for 1 s it answers the move, sends that place as the goal and ``stiff``.

Two hands: the one that drags the arm at its own pace, as hard as that takes, and one that
leans on it with 4 N at most and moves on only as the arm gives (``ScriptedTeacher.lean``):
the question "does moving the arm 10 cm take less than 5 N" asked of the arm itself. Left
stiff, the arm gives that hand 1 cm, and a lira that felt only displacement would take its
goal as right.

Beside lira's two ways, three that lira does not do, to show where the force at the start
comes from: a hand felt at 3 N in a noise-free force estimate (the real one has 1 N of
noise); the arm held at a soft 100 N/m while lira waits for an answer (a carried 0.1 kg box
would sag it 1 cm); and, as the floor under every way, the arm with no translational spring
(nor its damping) from the start, in gravity compensation: what is left is the arm's own
inertia and friction, which the dragging hand meets however lira lets the arm go. Prints,
per way: the hand's largest force, its median while on the arm, the seconds it was on the
arm (above 1 N), how far from the place meant the arm was let go, and the largest force's
ratio to the stiff arm's with the same hand.

Run: ``python benchmarks/bench_compliance.py`` (needs lira-cli[sim]; about a minute).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from lira_cli.live.feel import find_push, leaning, resting_at
from lira_cli.live.settings import FeelSettings
from lira_cli.robots.hands import ScriptedTeacher
from lira_cli.robots.physics.arm import PhysicalArm
from lira_cli.sim.tasks import HOME, TASKS

#: FrankaState's rate (Hz) and the time (s) a sample takes to reach lira and be acted on.
RATE, LATENCY = 30.0, 0.04
#: lira's feel (its push distance, lean force, rest radius, how long a move must rest).
FEEL = FeelSettings()
#: The force estimate's bias (N) and noise (N), as bench_teaching's robot has them.
BIAS, NOISE = np.array([1.5, -2.0, 3.0]), 1.0
#: The leaning hand's most force (N).
LEAN = 4.0
#: The control period (s) of the simulated robot's loop, and how long a trial lasts (s).
DT, LENGTH = 0.01, 8.0


@dataclass(frozen=True)
class Way:
    """How the arm is let go: follow the hand, comply, on what, from what stiffness."""

    name: str
    follow: bool = True
    comply: bool = False
    force_trigger: float | None = None
    hold_stiffness: float | None = None
    #: lira's own lean trigger on the noisy estimate; the hand's most force (None: drags).
    lean_trigger: bool = True
    lean: float | None = None


WAYS = [
    Way("dragging hand: left stiff (baseline)", follow=False, lean_trigger=False),
    Way("dragging hand: lira --compliance follow"),
    Way("dragging hand: lira --compliance stiffness", comply=True),
    Way("dragging hand: comply on 3 N, noise free (not lira)", comply=True, force_trigger=3.0),
    Way("dragging hand: 100 N/m, then comply (not lira)", comply=True, hold_stiffness=100.0),
    Way("dragging hand: no spring at all (the least any way can do)", hold_stiffness=0.0),
    Way(f"{LEAN:g} N hand: left stiff (baseline)", follow=False, lean_trigger=False, lean=LEAN),
    Way(f"{LEAN:g} N hand: lira --compliance follow", lean=LEAN),
    Way(f"{LEAN:g} N hand: lira --compliance stiffness", comply=True, lean=LEAN),
]


def trial(way: Way) -> tuple[float, float, float, float]:
    """The hand's largest and median force (N), its contact (s), and where the arm was let go
    from the place meant (m)."""
    arm = PhysicalArm(
        TASKS["stacking"].scenes["scenario_2"], HOME, force_bias=BIAS, force_noise=NOISE
    )
    arm.run(1.5)
    goal = arm.panda.ee_matrix()
    arm.goal(goal)
    if way.hold_stiffness is not None:
        # At rest on the goal, lira waiting for an answer: the stiffness goes there at once.
        controller = arm.panda.controller
        controller.set_gains(replace(arm.gains, translational=way.hold_stiffness))
        controller.stiffness[:3] = way.hold_stiffness
    meant = goal[:3, 3] + np.array([0.0, 0.1, 0.0])
    # Straight across: the 10 cm the goal speaks of, not lifted over (nothing stands between).
    teacher = ScriptedTeacher({}, "move", dt=DT, lean=way.lean, lift=0.0)
    # The estimate at rest on the goal, as lira takes it (the median of 0.3 s at 30 Hz).
    bias = np.median([arm.panda.external_force() for _ in range(9)], axis=0)
    resting = clean_force(arm)
    # When seen, the pose, the estimate, the force without bias and noise.
    samples: list[tuple[float, np.ndarray, np.ndarray, np.ndarray]] = []
    seen_t: list[float] = []
    seen_p: list[np.ndarray] = []
    seen_f: list[np.ndarray] = []
    sent, complying, answered = goal[:3, 3].copy(), False, False
    start = arm.panda.time
    while arm.panda.time - start < LENGTH:
        now = arm.panda.time
        if int(now * RATE) != int((now - DT) * RATE):
            seen = (now + LATENCY, arm.panda.ee_matrix(), arm.panda.external_force())
            samples.append((*seen, clean_force(arm)))
        while samples and samples[0][0] <= now:
            _, pose, force, clean = samples.pop(0)
            seen_t.append(now)
            seen_p.append(pose[:3, 3])
            seen_f.append(force - bias)
            offset = pose[:3, 3] - goal[:3, 3]
            leaned = way.lean_trigger and leaning(
                np.array(seen_t), np.array(seen_f), offset, FEEL.lean_force, FEEL.push_time,
                FEEL.reach_tolerance,
            )  # fmt: skip
            offsets = np.array(seen_p).reshape(-1, 3) - goal[:3, 3]
            felt = (
                find_push(np.array(seen_t), offsets, FEEL.push_distance, FEEL.push_time) is not None
                or leaned
                or (
                    way.force_trigger is not None
                    and np.linalg.norm(clean - resting) > way.force_trigger
                )
            )
            if felt and not complying and not answered:
                complying = True
                if way.comply:
                    arm.act("comply")
            if complying and way.follow:
                arm.goal(pose)
                sent = pose[:3, 3].copy()
        rest = resting_at(
            np.array(seen_t), np.array(seen_p).reshape(-1, 3), FEEL.move_rest, FEEL.rest_radius
        )
        if (
            not answered
            and rest is not None
            and np.linalg.norm(rest - goal[:3, 3]) > FEEL.push_distance
        ):
            answered, complying = True, False
            moved = goal.copy()
            moved[:3, 3] = rest
            arm.goal(moved)
            sent = rest
            if way.comply or way.hold_stiffness is not None:
                arm.act("stiff")
        ee = arm.panda.ee_matrix()[:3, 3]
        arm.touched(teacher.touch(now, sent, ee, arm.at_rest(), meant))
        arm.run(DT)
    # A hand still on the arm at the end (the stiff arm never rests where it means) is on
    # it until then.
    contacts = [(a, min(b, arm.panda.time), p) for a, b, p in arm.contacts()]
    hand = np.array(arm.hand).reshape(-1, 2)
    on = np.zeros(len(hand), dtype=bool)
    for a, b, _ in contacts:
        on |= (hand[:, 0] >= a) & (hand[:, 0] < b)
    peak = max((p for _, _, p in contacts), default=0.0)
    median = float(np.median(hand[on, 1])) if on.any() else 0.0
    contact = sum(b - a for a, b, _ in contacts)
    return peak, median, contact, float(np.linalg.norm(sent - meant))


def clean_force(arm: PhysicalArm) -> np.ndarray:
    """The force estimate without its bias and noise."""
    noise, arm.panda.force_noise = arm.panda.force_noise, 0.0
    try:
        return np.asarray(arm.panda.external_force() - BIAS, dtype=np.float64)
    finally:
        arm.panda.force_noise = noise


def main() -> None:
    """Print the table."""
    rows = [(way, *trial(way)) for way in WAYS]
    print(
        "way | largest hand force (N) | median (N) | contact (s) | let go from the place (mm) | largest / stiff arm's"
    )
    for way, peak, median, contact, off in rows:
        # The baseline: the stiff arm under the same hand, in the same run.
        baseline = next(r[1] for r in rows if r[0].lean == way.lean and not r[0].follow)
        print(
            f"{way.name} | {peak:.1f} | {median:.1f} | {contact:.1f} | {1000 * off:.1f} | "
            f"{peak / baseline:.2f}"
        )


if __name__ == "__main__":
    main()
