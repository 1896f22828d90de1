"""Samples arrive on the client's reader thread while the robot loop reads them."""

from __future__ import annotations

import sys
import threading
from collections.abc import Iterator

import numpy as np
import pytest

from lira_cli.live.state import HISTORY, Samples


@pytest.fixture
def switch_often() -> Iterator[None]:
    """Threads switch every microsecond, so that a reader is interrupted between any two
    steps (the interpreter's default is every 5 ms)."""
    previous = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    yield
    sys.setswitchinterval(previous)


@pytest.mark.usefixtures("switch_often")
def test_a_reader_sees_every_time_with_its_value_while_samples_arrive() -> None:
    samples: Samples[np.ndarray] = Samples()
    stop = threading.Event()

    def receive() -> None:  # as the client's reader thread does, as fast as it can
        t = 0.0
        while not stop.is_set():
            t += 1e-3
            samples.add(t, np.array([t, 0.0, 0.0]))

    reader = threading.Thread(target=receive)
    reader.start()
    try:
        # Each read is interrupted thousands of times (the buffer grows to HISTORY s of
        # samples, a thread switch every microsecond): 200 reads are enough to race.
        for _ in range(200):
            times, values = samples.since(0.0)
            assert len(times) == len(values)
            assert all(v[0] == t for t, v in zip(times, values, strict=True))
            latest = samples.latest()
            assert latest is None or latest[0] > 0.0
    finally:
        stop.set()
        reader.join()


def test_samples_older_than_the_history_are_dropped() -> None:
    samples: Samples[float] = Samples()
    for t in np.arange(0.0, 2 * HISTORY, 0.5):
        samples.add(float(t), float(t))
    times, values = samples.since(0.0)
    assert times[0] >= HISTORY - 0.5
    assert values[-1] == samples.latest() == 2 * HISTORY - 0.5
    assert len(samples) == len(times)
    assert samples.since(100 * HISTORY)[1] == []
