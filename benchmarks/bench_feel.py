"""lira's feel (``lira_cli.live.feel``) on a hold's worth of samples, against the per-sample
loops it replaced, in the same run.

While the arm holds a goal, lira looks at every sample since it came to rest, every 20 ms
(``motion.TICK``): the force estimate's running median (``leaning``, ``let_go_at``) and the
first run above a threshold (``find_push``). franka_ros publishes ``FrankaState`` at 30 Hz by
default; a lab that raises ``publish_rate`` to 1 kHz gives lira 2000 samples of a 2 s hold,
each tick. The baseline is the plain form: a ``numpy.median`` per sample, a Python loop over
the samples for the run. Both give the same answer (``tests/live/test_feel.py``); the bench
prints the time a tick takes each way and the ratio.

Run: ``python benchmarks/bench_feel.py [--seconds 2] [--runs 20]``.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np

from lira_cli.live.feel import SMOOTH, find_push, running_median
from lira_cli.live.motion import TICK


def per_sample_median(times: np.ndarray, values: np.ndarray) -> np.ndarray:
    """The baseline running median: one ``numpy.median`` per sample."""
    first = np.searchsorted(times, times - SMOOTH)
    return np.asarray([np.median(values[a : i + 1], axis=0) for i, a in enumerate(first)])


def looped_push(
    times: np.ndarray, signal: np.ndarray, threshold: float, min_time: float
) -> float | None:
    """The baseline push: a Python loop over the samples for the first run long enough."""
    above = np.linalg.norm(signal, axis=1) > threshold
    start: int | None = None
    for i, is_above in enumerate(above):
        start = (i if start is None else start) if is_above else None
        if start is not None and times[i] - times[start] >= min_time:
            return float(times[i])
    return None


def timed(work: Callable[[], object], runs: int) -> float:
    """The best of ``runs`` (s): the machine is shared, the least disturbed run is the cost."""
    best = float("inf")
    for _ in range(runs):
        t = time.perf_counter()
        work()
        best = min(best, time.perf_counter() - t)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=2.0, help="the hold's length (s)")
    parser.add_argument("--runs", type=int, default=20, help="runs of each, the best kept")
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    print(f"a tick's look at a {args.seconds:g} s hold (lira looks every {TICK * 1000:.0f} ms)")
    print(f"{'FrankaState rate':>16} | {'baseline (ms)':>13} | {'lira (ms)':>9} | ratio")
    for rate in (30.0, 125.0, 1000.0):
        times = np.arange(0.0, args.seconds, 1.0 / rate)
        # Noise of 1 N, a hand pressing 4 N in the second half: no run found early.
        forces = rng.normal(0.0, 1.0, (len(times), 3))
        forces[times > args.seconds / 2, 0] += 4.0

        def lira(t: np.ndarray = times, f: np.ndarray = forces) -> object:
            return find_push(t, running_median(t, f), 3.0, 0.15)

        def baseline(t: np.ndarray = times, f: np.ndarray = forces) -> object:
            return looped_push(t, per_sample_median(t, f), 3.0, 0.15)

        assert lira()[0] == baseline()  # type: ignore[index]
        old, new = timed(baseline, args.runs), timed(lira, args.runs)
        print(f"{rate:>13.0f} Hz | {old * 1000:>13.2f} | {new * 1000:>9.2f} | {old / new:.1f}x")


if __name__ == "__main__":
    main()
