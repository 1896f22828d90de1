"""A recording read into a demonstration: every frame must be seen while the demonstration runs."""

from __future__ import annotations

from pathlib import Path

from lira_cli.sim.conventions import Msg
from tests.support import Lira, assert_clean_failure, load, one_box_messages, write


def _seen_only_early(messages: list[Msg]) -> list[Msg]:
    t0 = messages[0][2]
    kept = []
    for m in messages:
        if m[0] == "/vrpn_client_node/target/pose" and m[2] > t0 + 300_000_000:
            continue
        if (
            m[1] in ("franka_msgs/FrankaState", "sensor_msgs/JointState")
            and m[2] < t0 + 1_500_000_000
        ):
            continue
        kept.append(m)
    return kept


def test_a_frame_seen_only_outside_the_demonstration_is_refused_or_left_out(
    lira: Lira, tmp_path: Path
) -> None:
    demo = write(tmp_path / "d.bag", _seen_only_early(one_box_messages()), "bag")
    out = tmp_path / "t.json"

    assert_clean_failure(
        lira(
            "learn",
            demo,
            "-o",
            out,
            "--frame",
            "/vrpn_client_node/target/pose",
            "--frame",
            "/vrpn_client_node/box/pose",
        ),
        1,
        "frame 'target'",
        "outside the demonstration",
    )
    assert not out.exists()
    # Found automatically, it is left out with a warning instead.
    result = lira("learn", demo, "-o", out)
    assert result.exit_code == 0, result.stderr
    assert "frame 'target'" in result.stderr
    assert "not a candidate" in result.stderr
    assert load(out)["frames"] == ["panda_link0", "box"]
