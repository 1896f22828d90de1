"""What the demonstrations cannot tell, said before the first question."""

from __future__ import annotations

from pathlib import Path

from tests.support import Lira, assert_clean_failure, load, one_box_demo, sample_demos


def test_frames_never_separated_are_a_warning_with_what_to_do(lira: Lira, tmp_path: Path) -> None:
    out = tmp_path / "task.json"

    result = lira("learn", *sample_demos("boxes"), "-o", out)

    assert result.exit_code == 0, result.stderr
    warning = (
        "frames box_green and box_orange never separated (box_orange stays 0.05 m above "
        "box_green in every demonstration): their goals cannot be told apart; move box_orange "
        "away from box_green in the next demonstration"
    )
    assert warning in result.stderr
    inspect = lira("inspect", out, "--json")
    assert inspect.exit_code == 0
    assert __import__("json").loads(inspect.stdout)["warnings"] == [warning]


def test_demonstrations_of_different_tasks_are_refused_unless_forced(
    lira: Lira, tmp_path: Path
) -> None:
    # The same box put on the target, and a recording of another task (the cup sample).
    mine = one_box_demo(tmp_path / "mine.bag")
    other = sample_demos("cup")[0]
    out = tmp_path / "task.json"

    refused = lira("learn", mine, other, "-o", out)

    assert_clean_failure(refused, 1, "agree on no frame", "--force")
    assert not out.exists()
    forced = lira("learn", mine, other, "-o", out, "--force")
    assert forced.exit_code == 0, forced.stderr
    assert "agree on no frame" in forced.stderr
    assert load(out)["segments"]
