"""``lira learn`` on long franka_ros recordings with a camera, against the container libraries.

Builds, with the simulator and the real writers, a recording made the way
franka_ros records: a 1 kHz ``franka_msgs/FrankaState``, a 30 Hz 320x240 rgb8
camera, six motion-capture ``PoseStamped`` at 125 Hz, the gripper's joint
states at 30 Hz and ``/tf_static``; as a ROS1 bag, and converted with
``rosbags-convert --dst-storage mcap --compress zstd --compress-mode storage``
into a rosbag2 directory with zstd chunks. Then, each in its own process, in
the same run:

- ``lira learn`` of one recording (uncompressed bag, lz4 bag, rosbag2 with
  zstd MCAP chunks) and of two (bags, rosbag2);
- the baseline: the container library merely walking the same recordings'
  needed topics (rosbags' ``Reader.messages`` on the bag, mcap's
  ``iter_messages(topics=...)`` on the MCAP; for two recordings, one process
  walking both: the sum of the two walks), and for a bag also rosbags
  decoding every needed message.

It prints wall time and peak RSS of each, and lira's ratio to the raw walk,
lira and the baseline taking turns run after run. ``lira learn`` also
hashes every file (SHA-256, the task's record of which recording it learned
from), so a last case times the reading pass alone, in this process: lira's
reader against the raw walk of the same topics. lira's modules are compiled
to bytecode first, as an installation does (the libraries' are).

Run: ``python benchmarks/bench_learn.py [--seconds 37] [--runs 3]``.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from rosbags.rosbag1 import Writer

from lira_cli.sim.conventions import franka_ros1
from lira_cli.sim.franka_msgs import ROS1_TYPES
from lira_cli.sim.motion import Demonstrator, pose, translate
from lira_cli.sim.tasks import HOME, grasp_in
from lira_cli.writing.typesys import TypeRegistry

START = 1_767_225_600.0
NEEDED = [
    "/tf_static",
    "/franka_state_controller/franka_states",
    "/franka_gripper/joint_states",
    *(f"/vrpn_client_node/obj{i}/pose" for i in range(6)),
]


def _timeline(seconds: float, seed: int) -> object:
    layout = {f"obj{i}": pose(0.35 + 0.07 * i, -0.3 + 0.1 * i, 0.05, 0.1 * i) for i in range(6)}
    teacher = Demonstrator(START + 1000 * seed, HOME, layout, np.random.default_rng(seed))
    teacher.hold(0.5)
    teacher.pick("obj0", grasp_in(0.02), 0.05)
    teacher.place(layout["obj5"] @ translate((0.0, 0.0, 0.05)) @ grasp_in(0.02))
    rest = seconds - (teacher.timeline().times[-1] - teacher.timeline().times[0])
    teacher.hold(max(rest, 0.5))
    return teacher.timeline()


def _convert() -> str:
    """rosbags' converter, installed beside this Python (a virtualenv need not be activated)."""
    beside = Path(sys.executable).with_name("rosbags-convert")
    return str(beside) if beside.exists() else shutil.which("rosbags-convert") or "rosbags-convert"


def write_franka_bag(path: Path, seconds: float, seed: int, compression: str = "none") -> None:
    """A franka_ros bag: FrankaState at 1 kHz next to a camera, mocap, gripper and /tf_static;
    uncompressed as ``rosbag record`` writes, or ``lz4``/``bz2`` chunks (``--lz4``, ``--bz2``)."""
    timeline = _timeline(seconds, seed)
    messages = franka_ros1(timeline, state_rate=30.0, mocap_rate=125.0)  # type: ignore[arg-type]
    # The simulator samples at 200 Hz; FrankaState is published at 1 kHz, each
    # message the latest simulated state with its own stamp.
    states = [m for m in messages if m[0] == "/franka_state_controller/franka_states"]
    others = [
        m
        for m in messages
        if m[0] != "/franka_state_controller/franka_states" and m[0] != "/joint_states"
    ]
    t0, t1 = states[0][2], states[-1][2]
    ticks = np.arange(t0, t1, 1_000_000)
    source = np.searchsorted([m[2] for m in states], ticks, side="right") - 1
    fast = []
    for tick, index in zip(ticks.tolist(), source.tolist(), strict=True):
        topic, msgtype, _, fields = states[index]
        header = {"stamp": {"sec": tick // 10**9, "nanosec": tick % 10**9}, "frame_id": ""}
        fast.append((topic, msgtype, tick, dict(fields, header=header)))
    pixels = np.random.default_rng(seed).integers(0, 255, 320 * 240 * 3, dtype=np.uint8)
    camera = [
        (
            "/camera/color/image_raw",
            "sensor_msgs/Image",
            int(t),
            {
                "header": {"frame_id": "camera"},
                "height": 240,
                "width": 320,
                "encoding": "rgb8",
                "step": 960,
                "data": pixels,
            },
        )
        for t in np.arange(t0, t1, 1e9 / 30)
    ]
    registry = TypeRegistry(1, ROS1_TYPES)
    everything = sorted(others + fast + camera, key=lambda m: m[2])
    writer = Writer(path)
    if compression != "none":
        writer.set_compression(Writer.CompressionFormat[compression.upper()])
    with writer:
        connections = {}
        for topic, msgtype, stamp, fields in everything:
            if topic not in connections:
                text, md5 = registry.definition(msgtype)
                connections[topic] = writer.add_connection(
                    topic, registry.fullname(msgtype), msgdef=text, md5sum=md5
                )
            writer.write(connections[topic], stamp, registry.serialize(msgtype, fields))


ROSBAGS_RAW = """
import sys
from rosbags.rosbag1 import Reader
needed = set(sys.argv[2:])
for path in sys.argv[1].split(","):
    with Reader(path) as reader:
        conns = [c for c in reader.connections if c.topic in needed]
        n = sum(1 for _ in reader.messages(connections=conns))
"""

ROSBAGS_DECODE = """
import sys
from rosbags.rosbag1 import Reader
from rosbags.typesys import Stores, get_typestore, get_types_from_msg
needed = set(sys.argv[2:])
for path in sys.argv[1].split(","):
    with Reader(path) as reader:
        store = get_typestore(Stores.ROS1_NOETIC)
        conns = [c for c in reader.connections if c.topic in needed]
        for c in conns:
            store.register(get_types_from_msg(c.msgdef.data, c.msgtype))
        for conn, _, raw in reader.messages(connections=conns):
            store.deserialize_ros1(raw, conn.msgtype)
"""

MCAP_RAW = """
import sys
from pathlib import Path
from mcap.reader import make_reader
needed = sys.argv[2:]
for path in sys.argv[1].split(","):
    for mcap in sorted(Path(path).glob("*.mcap")):
        with mcap.open("rb") as stream:
            n = sum(1 for _ in make_reader(stream).iter_messages(topics=needed))
"""


def measured(command: list[str]) -> tuple[float, float]:
    """Wall time (s) and peak RSS (MB) of ``command``, measured by a wrapper process."""
    wrapper = (
        "import resource, subprocess, sys, time\n"
        "t = time.perf_counter()\n"
        "code = subprocess.call(sys.argv[1:], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)\n"
        "wall = time.perf_counter() - t\n"
        "peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024\n"
        "print(wall, peak)\n"
        "sys.exit(code)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", wrapper, *command], capture_output=True, text=True, check=False
    )
    if out.returncode:
        sys.exit(f"{' '.join(command[:4])} failed:\n{out.stderr[-800:]}")
    wall, peak = out.stdout.split()
    return float(wall), float(peak)


def interleaved(runs: int, commands: list[list[str]]) -> list[tuple[float, float]]:
    """Best wall time and highest peak RSS of each command over ``runs`` rounds, the
    commands taking turns in each round (a slow moment of the machine hits all alike)."""
    results: list[list[tuple[float, float]]] = [[] for _ in commands]
    for _ in range(runs):
        for command, times in zip(commands, results, strict=True):
            times.append(measured(command))
    return [(min(t[0] for t in r), max(t[1] for t in r)) for r in results]


READ = """
import sys
from pathlib import Path
from lira_cli.demo.inventory import take_inventory
take_inventory(Path(sys.argv[1]))
"""


def in_process(runs: int, code: str, path: Path) -> float:
    """Best wall time of running ``code`` on ``path`` in this process, imports done beforehand."""
    import importlib  # noqa: PLC0415

    for module in ("rosbags.rosbag1", "mcap.reader", "lira_cli.demo.inventory"):
        importlib.import_module(module)
    times = []
    for _ in range(runs):
        argv, sys.argv = sys.argv, ["-", str(path), *NEEDED]
        start = time.perf_counter()
        exec(code, {})
        times.append(time.perf_counter() - start)
        sys.argv = argv
    return min(times)


def main() -> None:
    """Build the recordings and print lira against the baselines."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--seconds", type=float, default=37.0, help="length of each recording")
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args()
    lira = [sys.executable, "-m", "lira_cli"]
    here = Path.cwd()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        # Every run starts in the temporary folder, so that a source tree in the working
        # directory (a clone) is not what `python -m lira_cli` imports: the installed lira
        # is, as for a user. Its modules are compiled once, as pip compiles the container
        # libraries'; without this, with PYTHONDONTWRITEBYTECODE set, every run would
        # compile lira anew (0.2 s).
        os.chdir(folder)
        package = subprocess.run(
            [sys.executable, "-c", "import lira_cli, os; print(os.path.dirname(lira_cli.__file__))"],
            capture_output=True, text=True, check=True,
        ).stdout.strip()  # fmt: skip
        subprocess.run([sys.executable, "-m", "compileall", "-q", package], check=True)
        bags = []
        for seed in range(2):
            bag = folder / f"demo{seed}.bag"
            write_franka_bag(bag, args.seconds, seed)
            bags.append(bag)
        lz4 = folder / "demo0-lz4.bag"
        write_franka_bag(lz4, args.seconds, 0, "lz4")
        mcaps = []
        for bag in bags:
            dst = folder / f"{bag.stem}_mcap"
            subprocess.run(
                [_convert(), "--src", str(bag), "--dst", str(dst), "--dst-storage", "mcap",
                 "--compress", "zstd", "--compress-mode", "storage"],
                check=True, capture_output=True,
            )  # fmt: skip
            mcaps.append(dst)
        size = bags[0].stat().st_size / 1e6
        print(
            f"each ROS1 bag: {size:.0f} MB, {args.seconds:.0f} s (lz4: {lz4.stat().st_size / 1e6:.0f} MB); "
            f"best of {args.runs} interleaved runs, each its own process, peak RSS per process"
        )
        cases = [
            ("one ROS1 bag, uncompressed (rosbag record)", [bags[0]], ROSBAGS_RAW, "rosbags raw walk"),
            ("one ROS1 bag, lz4 chunks (rosbag record --lz4)", [lz4], ROSBAGS_RAW, "rosbags raw walk"),
            ("one rosbag2, mcap zstd chunks", [mcaps[0]], MCAP_RAW, "mcap iter_messages"),
            ("two ROS1 bags, uncompressed", bags, ROSBAGS_RAW, "rosbags raw walks of both"),
            ("two rosbag2, mcap zstd chunks", mcaps, MCAP_RAW, "mcap iter_messages of both"),
        ]  # fmt: skip
        task = folder / "task.json"
        for name, paths, code, label in cases:
            ours, base = interleaved(
                args.runs,
                [
                    [*lira, "learn", *map(str, paths), "-o", str(task), "--force"],
                    [sys.executable, "-c", code, ",".join(map(str, paths)), *NEEDED],
                ],
            )
            print(
                f"{name}: lira learn {ours[0]:.2f} s, {ours[1]:.0f} MB; {label} {base[0]:.2f} s, "
                f"{base[1]:.0f} MB: {ours[0] / base[0]:.2f}x"
            )
        ((decoded, peak),) = interleaved(
            args.runs, [[sys.executable, "-c", ROSBAGS_DECODE, str(bags[0]), *NEEDED]]
        )
        print(
            f"  (rosbags decoding every needed message of one bag: {decoded:.2f} s, {peak:.0f} MB)"
        )
        for name, path, code in (
            ("ROS1 bag", bags[0], ROSBAGS_RAW),
            ("ROS1 bag, lz4", lz4, ROSBAGS_RAW),
            ("rosbag2 + mcap zstd", mcaps[0], MCAP_RAW),
        ):
            raw = in_process(args.runs, code, path)
            reading = in_process(args.runs, READ, path)
            print(
                f"reading pass alone, {name}: lira {reading:.2f} s, raw walk {raw:.2f} s, "
                f"{reading / raw:.2f}x"
            )
        os.chdir(here)
        shutil.rmtree(folder, ignore_errors=True)


if __name__ == "__main__":
    main()
