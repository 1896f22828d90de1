"""Reading speed and memory of lira against straightforward baselines, in one run.

Every figure is a ratio measured in the same process on the same files, so it
holds on any machine:

1. ROS1 bag, all topics: lira's reader (each chunk once, in file order) against
   rosbags' ``Reader.messages`` (merged by time, re-reading a chunk at every
   switch between overlapping chunks), decoding every message in both.
2. A demonstration next to camera images, ``lira learn``'s reading pass
   against decoding every message of the recording (what a generic
   "read the bag into memory" script does): time and peak traced memory.

Run: ``python benchmarks/bench_read.py [--images N]``.
"""

from __future__ import annotations

import argparse
import tempfile
import time
import tracemalloc
from collections.abc import Callable
from functools import partial
from pathlib import Path

import numpy as np
from rosbags.rosbag1 import Reader as Bag1Reader

from lira_cli.demo.inventory import take_inventory
from lira_cli.recording import open_recording
from lira_cli.recording.typesys import make_codec
from lira_cli.sim import write_recording
from lira_cli.sim.conventions import ros2_tf
from lira_cli.sim.motion import Demonstrator, pose, translate
from lira_cli.sim.tasks import HOME, grasp_in

#: The real recordings of other projects' tools: ../shared/real-recordings beside the checkout
#: (as in the project's own workplace), or wherever --real says.
REAL = Path(__file__).resolve().parents[1].parent / "shared" / "real-recordings"
REAL_BAGS = ("ROS_example.bag", "example.bag")


def best_of(runs: int, call: Callable[[], object]) -> float:
    """Fastest wall time of ``runs`` calls (the least disturbed by other load)."""
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        call()
        times.append(time.perf_counter() - start)
    return min(times)


def peak_memory(call: Callable[[], object]) -> int:
    """Peak bytes traced by tracemalloc during ``call``."""
    tracemalloc.start()
    call()
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return peak


def rosbags_all(path: Path) -> int:
    """Baseline: rosbags' time-ordered reader, every message decoded."""
    count = 0
    with Bag1Reader(path) as reader:
        decoders = {
            c.id: make_codec(c.msgtype, "ros1", "msg", c.msgdef.data)[0].decode
            for c in reader.connections
        }
        for conn, _, raw in reader.messages():
            decoders[conn.id](raw)
            count += 1
    return count


def lira_all(path: Path) -> int:
    """lira's ROS1 adapter, every message decoded."""
    recording = open_recording(path)
    try:
        return sum(1 for _ in recording.messages([t.topic for t in recording.topics()]))
    finally:
        recording.close()


def demo_with_images(folder: Path, frames: int) -> Path:
    """A pick-and-place recording (ROS2 MCAP, /tf) with ``frames`` 640x480 mono images."""
    layout = {"box": pose(0.45, -0.15, 0.05, 0.3), "target": pose(0.55, 0.15, 0.05, -0.2)}
    teacher = Demonstrator(1_767_225_600.0, HOME, layout, np.random.default_rng(0))
    teacher.hold(0.5)
    teacher.pick("box", grasp_in(0.02), 0.05)
    teacher.place(layout["target"] @ translate((0.0, 0.0, 0.05)) @ grasp_in(0.02))
    teacher.hold(0.5)
    messages = ros2_tf(teacher.timeline())
    t0, t1 = messages[0][2], messages[-1][2]
    pixels = np.random.default_rng(1).integers(0, 255, 640 * 480, dtype=np.uint8)
    image = {
        "header": {"frame_id": "camera"},
        "height": 480,
        "width": 640,
        "encoding": "mono8",
        "step": 640,
    }
    stamps = np.linspace(t0, t1, frames).astype(int)
    images = [
        ("/camera/image_raw", "sensor_msgs/Image", int(t), dict(image, data=pixels)) for t in stamps
    ]
    path = folder / "with_images.mcap"
    write_recording(path, sorted(messages + images, key=lambda m: m[2]), "mcap")
    return path


def decode_everything(path: Path) -> int:
    """Baseline: every message of every topic decoded and kept, as a naive loader does."""
    recording = open_recording(path)
    try:
        return len(list(recording.messages([t.topic for t in recording.topics()])))
    finally:
        recording.close()


def main() -> None:
    """Print the ratios."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument(
        "--images", type=int, default=150, help="camera frames in the image recording"
    )
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument(
        "--real", type=Path, default=REAL, help="folder of ROS1 bags made by other tools"
    )
    args = parser.parse_args()

    bags = [args.real / name for name in REAL_BAGS if (args.real / name).exists()]
    if not bags:
        print(
            f"ROS1 half skipped: none of {', '.join(REAL_BAGS)} in {args.real} "
            "(give the folder with --real DIR)"
        )
    for bag in bags:
        assert lira_all(bag) == rosbags_all(bag)
        base = best_of(args.runs, partial(rosbags_all, bag))
        ours = best_of(args.runs, partial(lira_all, bag))
        print(
            f"ROS1 {bag.name}: rosbags time-merged {base:.3f} s, lira chunk-ordered {ours:.3f} s, {base / ours:.1f}x faster"
        )

    with tempfile.TemporaryDirectory() as tmp:
        path = demo_with_images(Path(tmp), args.images)
        size = path.stat().st_size / 1e6
        base = best_of(args.runs, lambda: decode_everything(path))
        ours = best_of(args.runs, lambda: take_inventory(path))
        print(
            f"{size:.0f} MB MCAP with images: decode everything {base:.3f} s, lira's pass {ours:.3f} s, {base / ours:.1f}x faster"
        )
        base_mem = peak_memory(lambda: decode_everything(path))
        ours_mem = peak_memory(lambda: take_inventory(path))
        print(
            f"peak traced memory: decode everything {base_mem / 1e6:.1f} MB, lira {ours_mem / 1e6:.1f} MB, "
            f"{base_mem / ours_mem:.0f}x less"
        )


if __name__ == "__main__":
    main()
