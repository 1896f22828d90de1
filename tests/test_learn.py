"""``lira learn``: from recordings on disk to the segments and candidates a person expects."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from lira_cli.sim import Container
from tests.support import (
    CONVENTIONS,
    SAMPLES,
    START,
    Lira,
    box_layout,
    learn_task,
    load,
    on_top_of,
    one_box_demo,
    one_box_layout,
    one_box_messages,
    one_box_timeline,
    pick_place,
    segment_candidates,
    valid,
    write,
)

# Every convention in every container it is recorded in by real setups.
MATRIX: list[tuple[str, Container, str]] = [
    ("franka_ros1", "bag", ".bag"),
    ("franka_ros1", "bag-lz4", ".bag"),
    ("franka_ros1", "bag-bz2", ".bag"),
    ("franka_ros1", "mcap-ros1", ".mcap"),
    ("ros2_tf", "mcap", ".mcap"),
    ("ros2_tf", "mcap-json", ".mcap"),
    ("ros2_tf", "rosbag2", ""),
    ("ros2_tf", "rosbag2-mcap", ""),
    ("ros2_tf", "rosbag2-zstd", ""),
    ("ros2_mocap", "rosbag2", ""),
    ("ros2_apriltag", "mcap", ".mcap"),
]


@pytest.mark.parametrize(("convention", "container", "suffix"), MATRIX)
def test_one_box_pick_and_place_gives_grasp_then_release(
    tmp_path: Path, lira: Lira, convention: str, container: Container, suffix: str
) -> None:
    demo = one_box_demo(tmp_path / f"demo{suffix}", convention, container)
    out = tmp_path / "task.json"

    result = lira("learn", demo, "-o", out)

    assert result.exit_code == 0, result.stderr
    task = load(out)
    assert [s["action_at_end"] for s in task["segments"]] == ["grasp", "release"]
    assert [s["gripper_closed"] for s in task["segments"]] == [False, True]
    # Segment 1: the manipulation prior keeps only the box that is carried next.
    assert valid(task, 1) == ["box"]
    assert {r for s, r in segment_candidates(task, 1).values() if s == "eliminated"} == {
        "manipulation-prior"
    }
    # Segment 2: the carried box cannot be the goal of the segment that carries it.
    assert segment_candidates(task, 2)["box"] == ("eliminated", "manipulated")
    assert "target" in valid(task, 2)
    assert task["segments"][1]["priors"][0]["frames"] == ["box"]
    assert task["history"] == []
    assert task["schema_version"] == 1


def test_franka_defaults_pick_the_arm_base_and_the_gripper_topic(
    tmp_path: Path, lira: Lira
) -> None:
    task = learn_task(lira, one_box_demo(tmp_path / "demo.bag"), tmp_path).task

    assert task["base_frame"] == "panda_link0"
    roles = task["demonstrations"][0]["roles"]
    assert roles["ee"] == "/franka_state_controller/franka_states"
    # /joint_states carries the fingers too; the gripper's own topic wins.
    assert roles["gripper"] == "/franka_gripper/joint_states"
    assert roles["frames"] == {
        "box": "/vrpn_client_node/box/pose",
        "target": "/vrpn_client_node/target/pose",
    }
    assert task["frames"] == ["panda_link0", "box", "target"]


def test_ros2_tf_defaults_exclude_the_robot_and_keep_objects(tmp_path: Path, lira: Lira) -> None:
    task = learn_task(lira, one_box_demo(tmp_path / "demo.mcap", "ros2_tf", "mcap"), tmp_path).task

    assert task["demonstrations"][0]["roles"]["ee"] == "tf:panda_hand_tcp"
    assert task["base_frame"] == "panda_link0"
    # No link, finger or hand frame, and not the mocap world above the base.
    assert task["frames"] == ["panda_link0", "box", "target"]


def test_goals_are_the_end_effector_pose_at_each_event(tmp_path: Path, lira: Lira) -> None:
    layout = one_box_layout()
    place = on_top_of(layout, "target")
    timeline = pick_place(layout, "box", place, seed=3)
    task = learn_task(
        lira, write(tmp_path / "d.mcap", CONVENTIONS["ros2_tf"](timeline), "mcap"), tmp_path
    ).task

    place_goal = next(
        c for c in task["segments"][1]["candidates"] if c["frames"] == ["panda_link0"]
    )
    # Within the teacher's few millimetres of the intended place pose.
    assert np.allclose(place_goal["relative_goal"]["position"], place[:3, 3], atol=0.01)
    target_goal = next(c for c in task["segments"][1]["candidates"] if c["frames"] == ["target"])
    assert np.allclose(target_goal["relative_goal"]["position"], [0.0, 0.0, 0.03], atol=0.01)


def three_demos(tmp_path: Path, container: Container = "bag", suffix: str = ".bag") -> list[Path]:
    rng = np.random.default_rng(7)
    paths = []
    for i in range(3):
        spots = rng.uniform([0.35, -0.3, -0.5], [0.7, 0.3, 0.5], size=(4, 3))
        layout = box_layout(
            box=tuple(spots[0]), target=tuple(spots[1]), left=tuple(spots[2]), right=tuple(spots[3])
        )
        timeline = pick_place(
            layout, "box", on_top_of(layout, "target"), seed=10 + i, start=START + 100 * i
        )
        paths.append(
            write(tmp_path / f"demo{i}{suffix}", CONVENTIONS["franka_ros1"](timeline), container)
        )
    return paths


def test_three_demonstrations_leave_only_the_target_valid_for_the_place(
    tmp_path: Path, lira: Lira
) -> None:
    demos = three_demos(tmp_path)
    out = tmp_path / "task.json"

    result = lira("learn", *demos, "-o", out)

    assert result.exit_code == 0, result.stderr
    task = load(out)
    assert valid(task, 2) == ["target"]
    place = segment_candidates(task, 2)
    assert place["panda_link0"] == ("eliminated", "variance")
    assert place["left"] == ("eliminated", "variance")
    assert place["right"] == ("eliminated", "variance")
    assert place["box"] == ("eliminated", "manipulated")
    target = next(c for c in task["segments"][1]["candidates"] if c["frames"] == ["target"])
    # Three demonstrations placed within a few millimetres: a small variance, not null.
    assert 0 < target["variance"] < 1e-4
    assert target["rotation_spread"] is not None
    assert [d["source"] for d in task["demonstrations"]] == [str(p) for p in demos]
    assert all(len(d["sha256"]) == 64 for d in task["demonstrations"])


def test_variance_is_null_with_one_demonstration(tmp_path: Path, lira: Lira) -> None:
    task = learn_task(lira, one_box_demo(tmp_path / "demo.bag"), tmp_path).task

    for segment in task["segments"]:
        assert all(
            c["variance"] is None and c["rotation_spread"] is None for c in segment["candidates"]
        )


def test_into_adds_demonstrations_and_recomputes_variance(tmp_path: Path, lira: Lira) -> None:
    demos = three_demos(tmp_path)
    out = tmp_path / "task.json"
    assert lira("learn", demos[0], "-o", out).exit_code == 0
    assert valid(load(out), 2) == ["panda_link0", "left", "right", "target"]

    result = lira("learn", "--into", out, demos[1], demos[2])

    assert result.exit_code == 0, result.stderr
    task = load(out)
    assert len(task["demonstrations"]) == 3
    assert valid(task, 2) == ["target"]


def test_into_keeps_eliminations_made_by_feedback(tmp_path: Path, lira: Lira) -> None:
    demos = three_demos(tmp_path)
    out = tmp_path / "task.json"
    assert lira("learn", demos[0], "-o", out).exit_code == 0
    task = load(out)
    # As a query answer would: the teacher ruled out 'left' for segment 2.
    left = next(c for c in task["segments"][1]["candidates"] if c["frames"] == ["left"])
    left.update(status="eliminated", reason="feedback")
    out.write_text(__import__("json").dumps(task))

    assert lira("learn", "--into", out, demos[1]).exit_code == 0

    assert segment_candidates(load(out), 2)["left"] == ("eliminated", "feedback")


def test_a_trailing_move_becomes_a_segment_unless_it_is_too_small(
    tmp_path: Path, lira: Lira
) -> None:
    timeline = one_box_timeline(seed=0, retreat=0.15)
    demo = write(tmp_path / "retreat.bag", CONVENTIONS["franka_ros1"](timeline), "bag")

    task = learn_task(lira, demo, tmp_path).task
    assert [s["action_at_end"] for s in task["segments"]] == ["grasp", "release", "none"]

    task = learn_task(lira, demo, tmp_path, "--min-displacement", "0.2").task
    assert [s["action_at_end"] for s in task["segments"]] == ["grasp", "release"]


def test_objects_of_different_widths_are_all_grasps(tmp_path: Path, lira: Lira) -> None:
    demo = SAMPLES / "fruit" / "demo1"

    task = learn_task(lira, demo, tmp_path).task

    # A 4 cm cucumber and a 6.5 cm apple with an 8 cm gripper: four events.
    assert [e["kind"] for e in task["demonstrations"][0]["events"]] == [
        "grasp",
        "release",
        "grasp",
        "release",
    ]
    assert task["parameters"]["width_change"] > 0
    assert task["parameters"]["closed_below"] is None


def test_absolute_thresholds_are_used_when_given(tmp_path: Path, lira: Lira) -> None:
    demo = one_box_demo(tmp_path / "demo.bag")

    task = learn_task(lira, demo, tmp_path, "--closed-below", "0.06", "--open-above", "0.07").task

    assert task["parameters"]["closed_below"] == 0.06
    assert task["parameters"]["open_above"] == 0.07
    assert task["parameters"]["width_change"] is None
    assert [s["action_at_end"] for s in task["segments"]] == ["grasp", "release"]


def test_explicit_roles_read_only_what_they_name(tmp_path: Path, lira: Lira) -> None:
    demo = one_box_demo(tmp_path / "demo.bag")

    task = learn_task(
        lira,
        demo,
        tmp_path,
        "--ee",
        "/franka_state_controller/franka_states",
        "--gripper",
        "/joint_states",
        "--frame",
        "goal=/vrpn_client_node/target/pose",
        "--frame",
        "vrpn_client_node/box/pose",
    ).task

    assert task["frames"] == ["panda_link0", "goal", "box"]
    assert task["demonstrations"][0]["roles"]["gripper"] == "/joint_states"
    assert valid(task, 1) == ["box"]


def test_objects_named_like_robot_parts_are_still_candidates(tmp_path: Path, lira: Lira) -> None:
    # Which frames are the robot comes from the TF tree, not from names.
    layout = box_layout(
        mug_handle=(0.45, -0.15, 0.3), tray_K=(0.55, 0.15, -0.2), shelf_link2=(0.6, -0.3, 0.0)
    )
    timeline = pick_place(layout, "mug_handle", on_top_of(layout, "tray_K"))
    demo = write(tmp_path / "names.mcap", CONVENTIONS["ros2_tf"](timeline), "mcap")

    task = learn_task(lira, demo, tmp_path).task

    assert task["frames"] == ["panda_link0", "mug_handle", "shelf_link2", "tray_K"]
    assert valid(task, 1) == ["mug_handle"]


def test_franka_links_on_tf_without_a_hand_frame_are_not_candidates(
    tmp_path: Path, lira: Lira
) -> None:
    from lira_cli.sim.conventions import arm_links, transform_fields

    timeline = one_box_timeline(seed=0)
    messages = CONVENTIONS["franka_ros1"](timeline)
    for i in range(0, len(timeline.times), 7):
        t = float(timeline.times[i])
        links = [
            transform_fields(t, p, c, e) for p, c, e in arm_links(timeline.ee2base[i], t, "panda")
        ]
        for link in links:
            link["header"]["seq"] = 0
        messages.append(("/tf", "tf2_msgs/TFMessage", round(t * 1e9), {"transforms": links}))
    messages.sort(key=lambda m: m[2])
    demo = write(tmp_path / "links.bag", messages, "bag")

    task = learn_task(lira, demo, tmp_path).task

    assert task["frames"] == ["panda_link0", "box", "target"]


def test_a_pose_topic_in_an_unconnected_frame_is_left_out_with_a_warning(
    tmp_path: Path, lira: Lira
) -> None:
    messages = one_box_messages("franka_ros1", seed=0)
    stray = [
        (
            "/vrpn_client_node/lamp/pose",
            m[1],
            m[2],
            {**m[3], "header": {**m[3]["header"], "frame_id": "lab"}},
        )
        for m in messages
        if m[0] == "/vrpn_client_node/target/pose"
    ]
    demo = write(tmp_path / "stray.bag", sorted(messages + stray, key=lambda m: m[2]), "bag")
    out = tmp_path / "task.json"

    result = lira("learn", demo, "-o", out)

    assert result.exit_code == 0, result.stderr
    assert "frame 'lamp' is not a candidate" in result.stderr
    assert "'lab'" in result.stderr
    assert load(out)["frames"] == ["panda_link0", "box", "target"]
    explicit = lira("learn", demo, "-o", out, "--force", "--frame", "/vrpn_client_node/lamp/pose")
    assert explicit.exit_code == 1
    assert "does not connect" in explicit.stderr


def test_the_same_recording_twice_is_a_warning(tmp_path: Path, lira: Lira) -> None:
    demo = one_box_demo(tmp_path / "demo.bag")
    out = tmp_path / "task.json"

    result = lira("learn", demo, demo, "-o", out)

    assert result.exit_code == 0
    assert "is the same recording as" in result.stderr


def test_into_ranks_without_what_the_teacher_ruled_out(tmp_path: Path, lira: Lira) -> None:
    task = tmp_path / "task.json"
    boxes = SAMPLES / "boxes"
    assert (
        lira("learn", boxes / "demo1.bag", "-o", task, "--variance-tolerance", "1e-7").exit_code
        == 0
    )
    data = load(task)
    # The teacher said the stack's goal depends on the orange box, not the green one.
    for c in data["segments"][1]["candidates"]:
        if c["frames"] in (["box_green"], ["panda_link0"]):
            c.update(status="eliminated", reason="feedback")
    task.write_text(__import__("json").dumps(data))

    result = lira("learn", "--into", task, boxes / "demo2.bag")

    assert result.exit_code == 0, result.stderr
    learned = load(task)
    assert learned["parameters"]["variance_tolerance"] == 1e-7  # the task's own, not the default
    assert valid(learned, 2) == ["box_orange"]


def test_into_refuses_a_named_setting_that_differs_even_if_it_is_the_default(
    tmp_path: Path, lira: Lira
) -> None:
    demo = one_box_demo(tmp_path / "demo.bag")
    task = tmp_path / "task.json"
    assert lira("learn", demo, "-o", task, "--manipulation-distance", "0.03").exit_code == 0

    result = lira("learn", "--into", task, demo, "--manipulation-distance", "0.02")

    assert result.exit_code == 2
    assert "--manipulation-distance 0.02 differs from the 0.03" in result.stderr
    assert lira("learn", "--into", task, demo).exit_code == 0
    assert load(task)["parameters"]["manipulation_distance"] == 0.03
