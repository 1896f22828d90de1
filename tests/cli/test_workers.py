"""--workers N reads recordings in parallel processes with exactly the result of one by one."""

from __future__ import annotations

from pathlib import Path

from tests.support import Lira, load, one_box_demo, sample_demos


def test_learn_with_workers_writes_the_same_task(lira: Lira, tmp_path: Path) -> None:
    demos = sample_demos("boxes")
    one, two = tmp_path / "one.json", tmp_path / "two.json"

    first = lira("learn", *demos, "-o", one, "--workers", "1")
    second = lira("learn", *demos, "-o", two, "--workers", "2")

    assert first.exit_code == 0, first.stderr
    assert second.exit_code == 0, second.stderr
    assert load(one) == load(two)
    assert first.stderr.replace(str(one), "T") == second.stderr.replace(str(two), "T")


def test_topics_with_workers_says_the_same(lira: Lira) -> None:
    recordings = [*sample_demos("boxes"), *sample_demos("cup")]

    assert lira.json("topics", *recordings, "--workers", "3") == lira.json(
        "topics", *recordings, "--workers", "1"
    )


def test_an_error_in_a_worker_is_the_same_one_line(lira: Lira, tmp_path: Path) -> None:
    good = one_box_demo(tmp_path / "good.bag")
    bad = tmp_path / "bad.bag"
    bad.write_bytes(b"#ROSBAG V1.2\n" + b"\0" * 64)

    results = [
        lira("learn", good, bad, "-o", tmp_path / f"{w}.json", "--workers", w) for w in ("1", "2")
    ]

    assert results[0].exit_code == results[1].exit_code != 0
    assert results[0].stderr == results[1].stderr
    assert results[0].stderr.startswith("lira: error: ")
    assert not (tmp_path / "2.json").exists()
