"""Fuzzing: mutated recordings, tasks and scenes give a clean LiraError or a result, never another
exception, in bounded time and memory.

Each reader (MCAP, ROS1 bag with lz4 and bz2 chunks, rosbag2 sqlite3) reads sample-sized
recordings with bytes flipped, runs overwritten, slices cut out or the end cut off;
``lira topics`` of such a recording is an error, the same table, or a warning. The
JSON-lines protocol takes random and adversarial answer lines (deep, long, many-digit,
of every JSON type, raw bytes): each is an answer or an ``invalid`` event and the question
again.
"""

from __future__ import annotations

import json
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
from lira_cli.model import Answer, load_model
from lira_cli.query import Invalid, load_scene
from lira_cli.query.answers import parse_answer_line
from lira_cli.recording import codecs
from tests.support import CONVENTIONS, SAMPLES, Lira, one_box_timeline, write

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


# --- lira topics of damaged recordings ------------------------------------------------------


def _table(listing: dict[str, Any]) -> list[tuple[object, ...]]:
    """What ``lira topics --json`` says of the topics and the TF tree."""
    return [
        *((t["topic"], t["types"], t["count"], t["first"], t["last"]) for t in listing["topics"]),
        *((f["frame"], f["parent"], f["static"], f["samples"]) for f in listing["tf_frames"]),
    ]


@pytest.mark.parametrize("kind", ["mcap", "bag-lz4", "bag-bz2"])
@settings(FUZZ, max_examples=40)
@given(data=st.data())
def test_lira_topics_of_a_damaged_recording_never_differs_without_a_warning(
    recordings: dict[str, Path], lira: Lira, tmp_path: Path, kind: str, data: Any
) -> None:
    source = recordings[kind]
    original = source.read_bytes()
    edits = data.draw(mutations(len(original)))
    path = tmp_path / f"damaged{source.suffix}"
    path.write_bytes(mutate(original, edits))

    result = lira("topics", path, "--json")

    assert result.exit_code in (0, 1), result.stderr
    assert "internal error" not in result.stderr
    assert "Traceback" not in result.stderr
    if result.exit_code == 1:
        assert "lira: error: " in result.stderr
        assert result.stdout == ""
        return
    listing = json.loads(result.stdout)["recordings"][0]
    if "lira: warning: " not in result.stderr:
        assert _table(listing) == _table(lira.json("topics", source)["recordings"][0]), edits


# --- the JSON-lines protocol ----------------------------------------------------------------

BROKEN = SAMPLES / "boxes" / "scenes" / "stack_broken.json"

_JSON = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(min_value=-(10**500), max_value=10**500)
    | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(max_size=20),
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=4)
    ),
    max_leaves=12,
)


@st.composite
def answer_lines(draw: Any) -> str:  # noqa: PLR0911 - one return per kind of line
    """A line a program might send: any JSON, an answer with odd fields, or an attack on the parser."""
    field = st.sampled_from(["answer", "direction", "position", "extra"])
    kind: st.SearchStrategy[object] = st.sampled_from(
        ["yes", "no", "skip", "push", "move", "maybe", 7, None, []]
    )
    answer = st.fixed_dictionaries(
        {"answer": kind}, optional={"direction": _JSON, "position": _JSON}
    )
    depth: int = draw(st.integers(1, 200_000))
    digits: int = draw(st.integers(1, 20_000))
    length: int = draw(st.integers(0, 300_000))
    choice = draw(st.integers(0, 6))
    if choice == 0:
        return json.dumps(draw(_JSON))
    if choice == 1:
        return json.dumps(draw(answer | st.dictionaries(field, _JSON, max_size=3)))
    if choice == 2:
        opening: str = draw(st.sampled_from("[{"))
        closing: str = draw(st.sampled_from(["", "]" * depth, "}"]))
        return opening * depth + closing
    if choice == 3:
        number = str(draw(st.sampled_from(["1", "-1", "0.", "1e"]))) + "9" * digits
        return '{"answer": "push", "direction": [' + number + ", 0, 0]}"
    if choice == 4:
        return '{"answer": "move", "x": "' + "a" * length + '"}'
    if choice == 5:
        raw: bytes = draw(st.binary(max_size=64))
        return raw.decode("utf-8", "surrogateescape")
    text: str = draw(st.text(max_size=64))
    return text.replace("\n", " ")


@settings(FUZZ, max_examples=500)
@given(line=answer_lines())
def test_any_answer_line_is_an_answer_quit_or_an_invalid_event(line: str) -> None:
    start = time.perf_counter()

    answer = parse_answer_line(line)

    assert answer is None or isinstance(answer, (Answer, Invalid))
    if isinstance(answer, Invalid):
        json.dumps(answer.message)  # it goes out as a protocol line
    assert time.perf_counter() - start < 1.0


@settings(FUZZ, max_examples=25)
@given(lines=st.lists(answer_lines(), min_size=1, max_size=4))
def test_a_query_answered_with_fuzzed_lines_asks_again_and_never_fails(
    learned: dict[str, Path], lira: Lira, tmp_path: Path, lines: list[str]
) -> None:
    task = tmp_path / "task.json"
    task.write_text(learned["boxes"].read_text())
    text = "".join(line.replace("\n", " ").replace("\r", " ") + "\n" for line in lines)

    result = lira(
        "query",
        task,
        "--scene",
        BROKEN,
        "--protocol",
        "jsonl",
        "--dry-run",
        stdin=(text + '{"answer": "yes"}\n' * 4).encode("utf-8", "surrogateescape"),
    )

    assert result.exit_code in (0, 130), result.stderr
    assert "internal error" not in result.stderr
    assert "Traceback" not in result.stderr
    events = [json.loads(line) for line in result.stdout.splitlines()]
    assert events[-1]["event"] == "done"
    for k, event in enumerate(events):
        if event["event"] == "invalid":
            assert events[k - 1]["event"] == events[k + 1]["event"] == "ask"
            assert events[k - 1] == events[k + 1]
