"""A noisy arm is never taken for a push; a real push is, within half a second, in its direction."""

from __future__ import annotations

import numpy as np
import pytest

from lira_cli.live.feel import (
    SMOOTH,
    find_push,
    leaning,
    let_go_at,
    path_deviation,
    resting_at,
    running_median,
)
from lira_cli.live.settings import FeelSettings

RATE = 125.0
FEEL = FeelSettings()


def _times(seconds: float) -> np.ndarray:
    return np.arange(0.0, seconds, 1.0 / RATE)


def _ramp(times: np.ndarray, onset: float, size: float, rise: float = 0.1) -> np.ndarray:
    """A hand pressing in from ``onset``, reaching ``size`` after ``rise`` seconds."""
    return np.asarray(size * np.clip((times - onset) / rise, 0.0, 1.0), dtype=np.float64)


@pytest.mark.parametrize("seed", range(5))
def test_mocap_jitter_of_1_mm_and_force_noise_of_1_n_are_never_a_push(seed: int) -> None:
    rng = np.random.default_rng(seed)
    times = _times(120.0)  # two minutes of holding a goal
    goal = np.array([0.4, 0.0, 0.1])
    positions = goal + rng.normal(0.0, 0.001, (len(times), 3))
    assert find_push(times, positions - goal, FEEL.push_distance, FEEL.push_time) is None
    forces = rng.normal(0.0, 1.0, (len(times), 3))
    assert find_push(times, forces, FEEL.push_force, FEEL.push_time) is None
    # Moving along the commanded path, with the same jitter: not a push either.
    start = np.array([0.55, 0.2, 0.3])
    along = np.clip(times / 2.0, 0.0, 1.0)[:, np.newaxis]
    moving = start + along * (goal - start) + rng.normal(0.0, 0.001, (len(times), 3))
    deviation = path_deviation(moving, start, goal)
    assert find_push(times, deviation, FEEL.push_distance, FEEL.push_time) is None
    # And the jittering arm holding still is at rest.
    assert resting_at(times, positions, FEEL.move_rest, FEEL.rest_radius) is not None


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize(
    ("signal", "size", "noise", "threshold"),
    [("displacement", 0.03, 0.001, FEEL.push_distance), ("force", 10.0, 1.0, FEEL.push_force)],
)
def test_a_push_of_3_cm_or_10_n_is_taken_within_half_a_second_in_its_direction(
    seed: int, signal: str, size: float, noise: float, threshold: float
) -> None:
    rng = np.random.default_rng(seed)
    times = _times(5.0)
    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    onset = 2.0
    values = _ramp(times, onset, size)[:, np.newaxis] * direction
    values += rng.normal(0.0, noise, values.shape)
    push = find_push(times, values, threshold, FEEL.push_time)
    assert push is not None, signal
    taken, felt = push
    assert onset < taken <= onset + 0.5
    assert np.degrees(np.arccos(np.clip(felt @ direction, -1.0, 1.0))) < 10.0


def test_a_push_while_moving_is_taken_off_the_path() -> None:
    times = _times(3.0)
    start, goal = np.array([0.55, 0.2, 0.3]), np.array([0.4, 0.0, 0.1])
    along = np.clip(times / 2.0, 0.0, 1.0)[:, np.newaxis]
    sideways = np.array([0.0, 0.0, 1.0])  # up, across the path
    positions = start + along * (goal - start) + _ramp(times, 1.0, 0.03)[:, np.newaxis] * sideways
    push = find_push(times, path_deviation(positions, start, goal), 0.015, 0.15)
    assert push is not None
    taken, felt = push
    assert 1.0 < taken < 1.5
    # Felt as the part of the push across the path (along it, it looks like the motion).
    path = (goal - start) / np.linalg.norm(goal - start)
    across = sideways - (sideways @ path) * path
    assert felt @ (across / np.linalg.norm(across)) > np.cos(np.radians(10.0))


@pytest.mark.parametrize("seed", range(5))
def test_a_hand_has_let_go_once_the_force_is_quiet_though_its_noise_is_not(seed: int) -> None:
    # 10 N for 0.8 s, then nothing but the estimate's noise (1 N an axis, whose size is above
    # half the 5 N threshold one sample in twenty): let go within half a second of the hand.
    rng = np.random.default_rng(seed)
    times = _times(4.0)
    direction = np.array([0.6, 0.8, 0.0])
    pressed = (times >= 1.0) & (times < 1.8)
    forces = 10.0 * pressed[:, np.newaxis] * direction + rng.normal(0.0, 1.0, (len(times), 3))
    taken = 1.15
    quiet = 0.3
    # While the hand is on the arm (and just after), it has not let go.
    for now in (1.3, 1.79, 1.8 + quiet - 0.05):
        seen = times <= now
        assert let_go_at(times[seen], forces[seen], FEEL.push_force / 2, quiet, taken) is None
    let_go = let_go_at(times, forces, FEEL.push_force / 2, quiet, taken)
    assert let_go is not None
    assert 1.8 <= let_go < 1.8 + 0.2
    # Pressing again (a second push) is a hand on the arm again.
    again = forces + 10.0 * (times >= 3.8)[:, np.newaxis] * direction
    assert let_go_at(times, again, FEEL.push_force / 2, quiet, taken) is None


@pytest.mark.parametrize("seed", range(5))
def test_a_hand_leaning_4_n_on_a_stiff_arm_is_felt_and_what_else_changes_the_force_is_not(
    seed: int,
) -> None:
    # Holding a goal at 400 N/m, the force estimate less its reading at rest (1 N of noise).
    rng = np.random.default_rng(seed)
    times = _times(3.0)
    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    noise = rng.normal(0.0, 1.0, (len(times), 3))
    step = _ramp(times, 1.0, 4.0)[:, np.newaxis] * direction
    tolerance = FEEL.reach_tolerance

    def felt(forces: np.ndarray, offset: np.ndarray) -> bool:
        return leaning(times, forces, offset, FEEL.lean_force, FEEL.push_time, tolerance)

    # A hand leaning 4 N takes the arm 1 cm its way, less than the push distance.
    assert FEEL.push_distance > 4.0 / 400.0
    assert felt(step + noise, 0.01 * direction)
    # Felt within half a second: what the first half second after the onset shows.
    early = times <= 1.5
    assert leaning(
        times[early], (step + noise)[early], 0.01 * direction, FEEL.lean_force,
        FEEL.push_time, tolerance,
    )  # fmt: skip
    # The same force while the arm stays on the goal (a box set down on another pressing
    # back as it settles): no hand.
    assert not felt(step + noise, 0.6 * tolerance * direction)
    # A hand that was on the arm when the reference was taken lets go: the force changes by
    # as much, and the arm comes back to the goal.
    assert not felt(-step + noise, np.zeros(3))
    # The arm off the goal the other way from the force (pressed back by what it touches).
    assert not felt(step + noise, -0.01 * direction)
    # And noise alone, the arm a millimetre off, never.
    assert not felt(noise, 0.001 * direction)


@pytest.mark.parametrize("rate", [30.0, 125.0, 1000.0])
def test_the_running_median_is_each_samples_median_over_the_last_tenth_of_a_second(
    rate: float,
) -> None:
    # Uneven sampling (a topic's messages do not arrive on the tick): each window has its own
    # length, and the vectorised medians must be those of the samples in it, one by one.
    rng = np.random.default_rng(int(rate))
    times = np.cumsum(rng.uniform(0.5, 1.5, 3000) / rate)
    forces = rng.normal(0.0, 1.0, (3000, 3)) + _ramp(times, times[1500], 5.0)[:, np.newaxis]
    first = np.searchsorted(times, times - SMOOTH)
    expected = [np.median(forces[a : i + 1], axis=0) for i, a in enumerate(first)]
    assert np.allclose(running_median(times, forces), expected)
    assert running_median(times[:0], forces[:0]).shape == (0, 3)
