"""The bundled sample data: every task learns what sample_data/README.md says it should."""

from __future__ import annotations

import json
from collections.abc import Iterator
from itertools import zip_longest
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from lira_cli.recording import open_recording
from lira_cli.sim.__main__ import generate
from lira_cli.sim.tasks import TASKS
from tests.support import SAMPLES, Lira, load, sample_demos, sample_flags, segment_candidates, valid


@pytest.mark.parametrize("name", sorted(TASKS))
def test_each_sample_is_small_and_learns_its_answer(lira: Lira, tmp_path: Path, name: str) -> None:
    task_def = TASKS[name]
    for path in sample_demos(name):
        size = (
            sum(p.stat().st_size for p in path.rglob("*")) if path.is_dir() else path.stat().st_size
        )
        assert size < 1_000_000, path
    out = tmp_path / "task.json"

    result = lira("learn", *sample_demos(name), "-o", out, *sample_flags(name))

    assert result.exit_code == 0, result.stderr
    task = load(out)
    assert [s["action_at_end"] for s in task["segments"]][: len(task_def.answer)] == [
        "grasp" if i % 2 == 0 else "release" for i in range(len(task_def.answer))
    ]
    for index, answer in enumerate(task_def.answer, start=1):
        # The true candidate is always still valid after learning.
        assert "+".join(answer) in valid(task, index), (index, valid(task, index))
        if index % 2 == 1:  # grasps: the manipulation prior leaves nothing else
            assert valid(task, index) == answer


def test_box_stacking_keeps_both_stacked_boxes_and_drops_the_base(
    learned: dict[str, Path],
) -> None:
    task = load(learned["boxes"])

    assert valid(task, 2) == ["box_green", "box_orange"]
    assert segment_candidates(task, 2)["panda_link0"] == ("eliminated", "variance")


def _leaves(value: Any) -> Iterator[Any]:
    """A decoded message's fields, depth first: numbers, strings and arrays."""
    if isinstance(value, (np.ndarray, str, bytes, int, float)):
        yield value
    elif isinstance(value, (list, tuple)):
        for item in value:
            yield from _leaves(item)
    else:
        for name in sorted(vars(value)) if hasattr(value, "__dict__") else value.__slots__:
            yield name
            yield from _leaves(getattr(value, name))


def _same_messages(shipped: Path, fresh: Path) -> None:
    """Every message again, on the same topic at the same time, with the same fields: numbers
    equal to 1e-12 (the last bits of a quaternion may differ between numpy and scipy builds;
    the compressed bytes then differ too)."""
    old, new = open_recording(shipped), open_recording(fresh)
    try:
        assert old.topics() == new.topics(), shipped
        topics = [t.topic for t in old.topics()]
        for a, b in zip_longest(old.messages(topics), new.messages(topics)):
            assert a is not None, (shipped, "made again with a message more")
            assert b is not None, (shipped, "made again with a message fewer")
            assert (a.topic, a.time, a.msgtype) == (b.topic, b.time, b.msgtype), shipped
            for x, y in zip_longest(_leaves(a.data), _leaves(b.data)):
                if isinstance(x, (float, np.ndarray)):
                    assert np.allclose(x, y, rtol=0.0, atol=1e-12), (shipped, a.topic, a.time)
                else:
                    assert x == y, (shipped, a.topic, a.time)
    finally:
        old.close()
        new.close()


def test_the_simulator_makes_the_same_samples_again(tmp_path: Path) -> None:
    for task in TASKS.values():
        generate(task, tmp_path, seed=2020)

    for shipped in sorted(p for p in SAMPLES.rglob("*") if p.is_file() and p.name != "README.md"):
        fresh = tmp_path / shipped.relative_to(SAMPLES)
        assert fresh.is_file(), shipped
        if (shipped.parent / "metadata.yaml").is_file() and shipped.name != "metadata.yaml":
            _same_messages(shipped.parent, fresh.parent)  # a rosbag2 directory
        elif shipped.suffix in (".bag", ".mcap"):
            _same_messages(shipped, fresh)
        else:
            assert fresh.read_bytes() == shipped.read_bytes(), shipped
    made = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*") if p.is_file())
    assert made == sorted(
        p.relative_to(SAMPLES) for p in SAMPLES.rglob("*") if p.is_file() and p.name != "README.md"
    )


def test_sample_recordings_in_every_container_have_the_documented_roles(lira: Lira) -> None:
    fruit = lira.json("topics", SAMPLES / "fruit" / "demo1")["recordings"][0]
    assert fruit["format"] == "rosbag2 (sqlite3)"
    assert fruit["roles"]["ee"] == "tf:fr3_hand_tcp"
    between = lira.json("topics", SAMPLES / "cucumber_box" / "demo1")["recordings"][0]
    assert between["roles"]["frames"]["box_left"] == "tf:box_left"
    assert json.dumps(between)  # plain JSON all the way down
