"""Fuzzing: mutated recordings, tasks and scenes give a clean LiraError or a result, never another
exception, in bounded time and memory.

Each reader (MCAP, ROS1 bag with lz4 and bz2 chunks, rosbag2 sqlite3) reads sample-sized
recordings with bytes flipped, runs overwritten, slices cut out or the end cut off.
"""

from __future__ import annotations

import time
import tracemalloc
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from lira_cli.demo.inventory import take_inventory
from lira_cli.demo.roles import RoleSpec
from lira_cli.errors import LiraError
from lira_cli.model import load_model
from lira_cli.query import load_scene
from lira_cli.recording import codecs
from tests.support import CONVENTIONS, SAMPLES, one_box_timeline, write

#: Each example must finish within this (s) and peak below this many traced bytes.
SECONDS = 20.0
PEAK = 300_000_000


@st.composite
def mutations(draw: Any, size: int) -> list[tuple[str, int, int, int]]:
    """A few edits of a file of ``size`` bytes: ``(kind, position, length, byte)``."""
    kinds = st.sampled_from(["flip", "overwrite", "cut out", "truncate"])
    edit = st.tuples(
        kinds,
        st.integers(0, max(size - 1, 0)),
        st.integers(1, 4096),
        st.integers(0, 255),
    )
    edits: list[tuple[str, int, int, int]] = draw(st.lists(edit, min_size=1, max_size=4))
    return edits


def mutate(data: bytes, edits: list[tuple[str, int, int, int]]) -> bytes:
    out = bytearray(data)
    for kind, where, length, value in edits:
        position = min(where, max(len(out) - 1, 0))
        if kind == "flip" and out:
            out[position] ^= 1 << (value % 8)
        elif kind == "overwrite":
            out[position : position + length] = bytes([value]) * len(
                out[position : position + length]
            )
        elif kind == "cut out":
            del out[position : position + length]
        else:
            del out[position:]
    return bytes(out)


def bounded(call: Callable[[], object]) -> None:
    """``call`` gives a result or a LiraError, quickly and in bounded memory.

    The inflation limit is lowered to 16 MiB, so that the bound checks that nothing
    is held beyond it (at 512 MiB a mutated chunk may legitimately inflate that far).
    """
    codecs.MAX_INFLATE, limit = 16 * 1024 * 1024, codecs.MAX_INFLATE
    try:
        _measured(call)
    finally:
        codecs.MAX_INFLATE = limit


def _measured(call: Callable[[], object]) -> None:
    tracemalloc.start()
    start = time.perf_counter()
    try:
        call()
    except LiraError:
        pass
    finally:
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
    assert time.perf_counter() - start < SECONDS
    assert peak < PEAK, peak


@pytest.fixture(scope="module")
def recordings(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("fuzz")
    timeline = one_box_timeline()
    return {
        "mcap": write(folder / "d.mcap", CONVENTIONS["ros2_tf"](timeline), "mcap"),
        "bag-lz4": write(folder / "d-lz4.bag", CONVENTIONS["franka_ros1"](timeline), "bag-lz4"),
        "bag-bz2": write(folder / "d-bz2.bag", CONVENTIONS["franka_ros1"](timeline), "bag-bz2"),
        "db3": next(
            write(folder / "bag", CONVENTIONS["ros2_tf"](timeline), "rosbag2").glob("*.db3")
        ),
    }


FUZZ = settings(
    max_examples=60,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)


@pytest.mark.parametrize("kind", ["mcap", "bag-lz4", "bag-bz2", "db3"])
@FUZZ
@given(data=st.data())
def test_a_mutated_recording_is_read_or_refused_cleanly(
    recordings: dict[str, Path], tmp_path: Path, kind: str, data: Any
) -> None:
    source = recordings[kind]
    original = source.read_bytes()
    edits = data.draw(mutations(len(original)))
    path = tmp_path / f"mutated{source.suffix}"
    path.write_bytes(mutate(original, edits))

    bounded(lambda: take_inventory(path))


@FUZZ
@given(data=st.data())
def test_a_mutated_task_file_loads_or_is_refused_cleanly(tmp_path: Path, data: Any) -> None:
    # The golden task of the box-stacking sample: a real task file lira wrote.
    original = (Path(__file__).parent / "learn" / "golden" / "boxes.task.json").read_bytes()
    path = tmp_path / "task.json"
    path.write_bytes(mutate(original, data.draw(mutations(len(original)))))

    bounded(lambda: load_model(path))


@FUZZ
@given(data=st.data())
def test_a_mutated_scene_loads_or_is_refused_cleanly(tmp_path: Path, data: Any) -> None:
    original = (SAMPLES / "boxes" / "scenes" / "stack_broken.json").read_bytes()
    path = tmp_path / "scene.json"
    path.write_bytes(mutate(original, data.draw(mutations(len(original)))))

    bounded(lambda: load_scene(path, RoleSpec()))


def test_the_fuzzed_recordings_are_readable_unmutated(recordings: dict[str, Path]) -> None:
    for path in recordings.values():
        inventory = take_inventory(path)
        assert inventory.tf.edges or inventory.poses
