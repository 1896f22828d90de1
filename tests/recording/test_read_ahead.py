"""Chunks read ahead in a helper thread: the same arrays, warnings, damage and task as one thread."""

from __future__ import annotations

import dataclasses
import json
import os
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from lira_cli.demo.inventory import take_inventory
from lira_cli.recording import ahead, mcap, rosbag1_chunks
from tests.recording.test_real_recordings import REAL_RECORDINGS, needs_real
from tests.support import (
    CONVENTIONS,
    REAL,
    SAMPLES,
    Lira,
    one_box_timeline,
    sample_demos,
    sample_flags,
    write,
)

SAMPLE_TASKS = sorted(p.name for p in SAMPLES.iterdir() if p.is_dir())


def _plain(value: Any) -> Any:
    """Everything an inventory holds, as values that compare exactly (arrays by their bytes)."""
    if isinstance(value, np.ndarray):
        return (value.dtype.str, value.shape, value.tobytes())
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    return value


def _inventory(path: Path, depth: int, monkeypatch: pytest.MonkeyPatch) -> Any:
    monkeypatch.setattr(ahead, "READ_AHEAD", depth)
    inventory = take_inventory(path)
    return _plain(inventory), inventory.reading_warnings()


def _threads_used(monkeypatch: pytest.MonkeyPatch) -> set[str]:
    """The names of the threads that read chunks from now on."""
    names: set[str] = set()
    for module in (rosbag1_chunks, mcap):
        original = module.chunk_data

        def spy(*args: Any, _original: Callable[..., bytes] = original) -> bytes:
            names.add(threading.current_thread().name)
            return _original(*args)

        monkeypatch.setattr(module, "chunk_data", spy)
    return names


@pytest.mark.parametrize("task", SAMPLE_TASKS)
def test_each_sample_task_is_learned_the_same_with_the_helper_thread_and_without(
    tmp_path: Path, lira: Lira, monkeypatch: pytest.MonkeyPatch, task: str
) -> None:
    demos = sample_demos(task)
    tasks = []
    for depth in (0, ahead.READ_AHEAD):
        monkeypatch.setattr(ahead, "READ_AHEAD", depth)
        out = tmp_path / f"task{depth}.json"
        result = lira("learn", *demos, *sample_flags(task), "-o", out)
        assert result.exit_code == 0, result.stderr
        tasks.append((json.loads(out.read_text()), result.stderr.replace(str(out), "TASK")))

    assert ahead.READ_AHEAD > 0
    assert tasks[0] == tasks[1]


@pytest.mark.parametrize(
    "demo",
    [d for task in SAMPLE_TASKS for d in sample_demos(task)],
    ids=lambda p: p.parent.name + "/" + p.name,
)
def test_each_sample_recording_is_read_the_same_with_the_helper_thread_and_without(
    monkeypatch: pytest.MonkeyPatch, demo: Path
) -> None:
    assert _inventory(demo, 2, monkeypatch) == _inventory(demo, 0, monkeypatch)


@needs_real
@pytest.mark.parametrize("name", REAL_RECORDINGS)
def test_each_real_recording_is_read_the_same_with_the_helper_thread_and_without(
    monkeypatch: pytest.MonkeyPatch, name: str
) -> None:
    threaded = _inventory(REAL / name, 2, monkeypatch)
    alone = _inventory(REAL / name, 0, monkeypatch)

    assert threaded == alone


@pytest.mark.parametrize(
    ("container", "suffix"), [("bag-lz4", ".bag"), ("bag-bz2", ".bag"), ("mcap", ".mcap")]
)
def test_the_chunks_are_inflated_in_the_helper_thread(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, container: Any, suffix: str
) -> None:
    convention = CONVENTIONS["franka_ros1" if container.startswith("bag") else "ros2_tf"]
    path = write(tmp_path / f"demo{suffix}", convention(one_box_timeline(tail=6.0)), container)
    names = _threads_used(monkeypatch)

    take_inventory(path)

    assert names
    assert all(n.startswith("lira-read") for n in names), names


def _damaged_lz4_bag(folder: Path) -> Path:
    """A ROS1 bag whose second of several lz4 chunks does not inflate."""
    from tests.recording.test_damage import _rosbag1_chunks

    full = write(
        folder / "full.bag", CONVENTIONS["franka_ros1"](one_box_timeline(tail=20.0)), "bag-lz4"
    )
    data = bytearray(full.read_bytes())
    chunks = _rosbag1_chunks(bytes(data))
    assert len(chunks) >= 3
    offset, _ = chunks[1]
    data[offset + 6] ^= 0x01  # the frame descriptor's content size: guarded by its checksum
    damaged = folder / "damaged.bag"
    damaged.write_bytes(bytes(data))
    return damaged


def _damaged_mcap(folder: Path) -> Path:
    """An MCAP whose second of several chunks fails its CRC."""
    from tests.recording.test_damage import _mcap_records

    full = write(folder / "full.mcap", CONVENTIONS["ros2_tf"](one_box_timeline(tail=20.0)), "mcap")
    data = bytearray(full.read_bytes())
    chunks = [r for r in _mcap_records(bytes(data)) if r[1] == 0x06]
    assert len(chunks) >= 3
    offset, _, length = chunks[1]
    data[offset + 9 + length - 10] ^= 0x01
    damaged = folder / "damaged.mcap"
    damaged.write_bytes(bytes(data))
    return damaged


@pytest.mark.parametrize("damaged", [_damaged_lz4_bag, _damaged_mcap])
def test_a_damaged_chunk_found_by_the_helper_thread_is_reported_as_by_one_thread(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, damaged: Callable[[Path], Path]
) -> None:
    path = damaged(tmp_path)
    found: list[str] = []
    for module in (rosbag1_chunks, mcap):
        original = module.chunk_data

        def spy(*args: Any, _original: Callable[..., bytes] = original) -> bytes:
            try:
                return _original(*args)
            except Exception:
                found.append(threading.current_thread().name)
                raise

        monkeypatch.setattr(module, "chunk_data", spy)

    threaded, threaded_warnings = _inventory(path, 2, monkeypatch)
    assert found
    assert found[0].startswith("lira-read")
    alone, alone_warnings = _inventory(path, 0, monkeypatch)

    assert threaded_warnings == alone_warnings
    assert any("damaged" in w and "recovered" in w for w in threaded_warnings), threaded_warnings
    assert threaded == alone


def test_only_the_wanted_records_of_an_uncompressed_bag_are_read_and_a_wrong_index_falls_back(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    messages = CONVENTIONS["franka_ros1"](one_box_timeline())
    pixels = np.random.default_rng(0).integers(0, 255, 320 * 240, dtype=np.uint8)
    image = {"header": {"frame_id": "camera"}, "height": 240, "width": 320}
    image |= {"encoding": "mono8", "step": 320, "data": pixels}
    t0, t1 = messages[0][2], messages[-1][2]
    frames = [
        ("/camera/image_raw", "sensor_msgs/Image", int(t), image) for t in np.linspace(t0, t1, 100)
    ]
    path = write(tmp_path / "images.bag", sorted(messages + frames, key=lambda m: m[2]), "bag")
    read: list[int] = []
    original = os.preadv

    def counting(fd: int, buffers: list[memoryview], offset: int) -> int:
        read.append(sum(len(b) for b in buffers))
        done: int = original(fd, buffers, offset)
        return done

    monkeypatch.setattr(os, "preadv", counting)
    expected = _inventory(path, 0, monkeypatch)

    assert 0 < sum(read) < (path.stat().st_size - 100 * pixels.nbytes) * 2

    # The index entries of the images moved half a record down: the places they leave for
    # the wanted records are too short, so those chunks are read whole, with the same result.
    monkeypatch.setattr(rosbag1_chunks, "_grouped", _with_images_moved(rosbag1_chunks._grouped))
    assert _inventory(path, 0, monkeypatch) == expected


def _with_images_moved(grouped: Callable[..., Any]) -> Callable[..., Any]:
    def moved(fd: int, group: list[Any], wanted: dict[int, Any]) -> Any:
        for _, info, _ in group:
            for conn, (times, offsets) in list(info.entries.items()):
                if conn not in wanted and len(offsets):
                    info.entries[conn] = (times, offsets - 20)
        result = grouped(fd, group, wanted)
        assert result == ([], 0)  # nothing taken from the group: chunk by chunk
        return result

    return moved
