"""Gripper events: hysteresis and dwell keep noise and slow closings to one event each; thresholds."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lira_cli.demo.events import Thresholds, auto_thresholds, detect_events
from lira_cli.errors import DataError, UsageError
from lira_cli.geometry.tracks import GripperTrack
from lira_cli.sim.conventions import franka_ros1
from lira_cli.sim.motion import Demonstrator
from lira_cli.sim.tasks import HOME
from tests.support import (
    SAMPLES,
    START,
    Lira,
    assert_clean_failure,
    box_layout,
    learn_task,
    one_box_demo,
    write,
)

RATE = 30.0


def signal(*pieces: tuple[float, float, float]) -> GripperTrack:
    """Piecewise-linear widths: ``(duration s, start width, end width)``."""
    widths = [np.linspace(a, b, max(2, int(d * RATE)), endpoint=False) for d, a, b in pieces]
    values = np.concatenate(widths)
    return GripperTrack(np.arange(len(values)) / RATE, values)


def kinds(track: GripperTrack, thresholds: Thresholds, dwell: float = 0.1) -> list[str]:
    return [kind for _, kind in detect_events(track, thresholds, dwell)[1]]


PICK_PLACE = [
    (1.0, 0.08, 0.08),
    (0.6, 0.08, 0.05),
    (2.0, 0.05, 0.05),
    (0.6, 0.05, 0.08),
    (1.0, 0.08, 0.08),
]


def test_one_grasp_and_one_release() -> None:
    track = signal(*PICK_PLACE)
    thresholds = auto_thresholds([("demo", track)])

    assert kinds(track, thresholds) == ["grasp", "release"]
    assert thresholds.width_change == pytest.approx(0.15 * 0.03)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000), st.floats(0.0, 0.0008))
def test_noise_gives_no_extra_events(seed: int, noise: float) -> None:
    track = signal(*PICK_PLACE)
    noisy = GripperTrack(
        track.times,
        track.values + np.random.default_rng(seed).normal(0.0, noise, len(track.values)),
    )

    assert kinds(noisy, auto_thresholds([("demo", noisy)])) == ["grasp", "release"]
    assert kinds(noisy, Thresholds(closed_below=0.06, open_above=0.07)) == ["grasp", "release"]


def test_a_slow_wavering_close_is_one_event() -> None:
    track = signal(
        (1.0, 0.08, 0.08),
        (1.5, 0.08, 0.062),
        (0.3, 0.062, 0.066),
        (1.5, 0.066, 0.05),
        (2.0, 0.05, 0.05),
        (0.6, 0.05, 0.08),
    )

    assert kinds(track, auto_thresholds([("demo", track)])) == ["grasp", "release"]
    assert kinds(track, Thresholds(closed_below=0.065, open_above=0.07)) == ["grasp", "release"]


def test_a_spike_shorter_than_the_dwell_is_ignored() -> None:
    track = signal(*PICK_PLACE)
    values = track.values.copy()
    values[10:12] = 0.03  # two samples, 67 ms
    spiky = GripperTrack(track.times, values)

    assert kinds(spiky, Thresholds(width_change=0.01), dwell=0.1) == ["grasp", "release"]
    assert kinds(spiky, Thresholds(width_change=0.01), dwell=0.0) == [
        "grasp",
        "release",
        "grasp",
        "release",
    ]


def test_objects_of_several_widths_in_one_recording() -> None:
    track = signal(
        (1.0, 0.08, 0.08),
        (0.6, 0.08, 0.04),
        (2.0, 0.04, 0.04),
        (0.6, 0.04, 0.08),
        (1.0, 0.08, 0.08),
        (0.6, 0.08, 0.068),
        (2.0, 0.068, 0.068),
        (0.6, 0.068, 0.08),
        (1.0, 0.08, 0.08),
    )

    assert kinds(track, auto_thresholds([("demo", track)])) == [
        "grasp",
        "release",
        "grasp",
        "release",
    ]


def test_a_bool_gripper() -> None:
    values = np.r_[np.zeros(30), np.ones(60), np.zeros(30)]
    track = GripperTrack(np.arange(120) / RATE, values, binary=True)

    closed, events = detect_events(track, Thresholds(), 0.1)

    assert not closed
    assert [k for _, k in events] == ["grasp", "release"]
    assert events[0][0] == pytest.approx(1.0)


def test_event_times_are_where_the_new_state_began() -> None:
    track = signal(*PICK_PLACE)

    events = detect_events(track, Thresholds(closed_below=0.065, open_above=0.07), 0.1)[1]

    assert events[0][0] == pytest.approx(1.0 + 0.6 * 0.5, abs=1 / RATE)


def test_a_gripper_that_never_moves() -> None:
    track = signal((5.0, 0.08, 0.0795))

    with pytest.raises(DataError, match="no gripper events"):
        auto_thresholds([("still.bag", track)])


def test_thresholds_go_together() -> None:
    with pytest.raises(UsageError):
        auto_thresholds([], closed_below=0.05)


def test_a_recording_whose_gripper_never_closes_is_refused(lira: Lira, tmp_path: Path) -> None:
    layout = box_layout(box=(0.45, -0.15, 0.3))
    teacher = Demonstrator(START, HOME, layout, np.random.default_rng(0))
    teacher.move(layout["box"] @ np.diag([1.0, -1.0, -1.0, 1.0]))
    teacher.hold(1.0)
    demo = write(tmp_path / "still.bag", franka_ros1(teacher.timeline()), "bag")

    result = lira("learn", demo, "-o", tmp_path / "task.json")

    assert_clean_failure(result, 1, str(demo), "no gripper events")
    assert not (tmp_path / "task.json").exists()


def test_objects_of_different_widths_are_all_grasps(tmp_path: Path, lira: Lira) -> None:
    demo = SAMPLES / "fruit" / "demo1"

    task = learn_task(lira, demo, tmp_path).task

    # A 4 cm cucumber and a 6.5 cm apple with an 8 cm gripper: four events.
    assert [e["kind"] for e in task["demonstrations"][0]["events"]] == [
        "grasp",
        "release",
        "grasp",
        "release",
    ]
    assert task["parameters"]["width_change"] > 0
    assert task["parameters"]["closed_below"] is None


def test_absolute_thresholds_are_used_when_given(tmp_path: Path, lira: Lira) -> None:
    demo = one_box_demo(tmp_path / "demo.bag")

    task = learn_task(lira, demo, tmp_path, "--closed-below", "0.06", "--open-above", "0.07").task

    assert task["parameters"]["closed_below"] == 0.06
    assert task["parameters"]["open_above"] == 0.07
    assert task["parameters"]["width_change"] is None
    assert [s["action_at_end"] for s in task["segments"]] == ["grasp", "release"]
