"""Which topic or TF frame plays which role: defaults that pick, flags that name, clear refusals."""

from __future__ import annotations

from pathlib import Path

import pytest

from lira_cli.demo.inventory import Inventory, take_inventory
from lira_cli.demo.roles import Roles, RoleSpec, Source, frame_name_for_topic, resolve_roles
from lira_cli.errors import RoleError
from lira_cli.sim.conventions import arm_links, transform_fields
from tests.support import (
    CONVENTIONS,
    Lira,
    assert_clean_failure,
    box_layout,
    learn_task,
    load,
    on_top_of,
    one_box_demo,
    one_box_messages,
    one_box_timeline,
    pick_place,
    valid,
    write,
)


def inventory(tmp_path: Path, convention: str = "franka_ros1") -> Inventory:
    """The inventory of the one-box demonstration recorded in ``convention``."""
    if convention == "franka_ros1":
        return take_inventory(one_box_demo(tmp_path / "demo.bag", convention, "bag"))
    return take_inventory(one_box_demo(tmp_path / "demo.mcap", convention, "mcap"))


def test_no_end_effector_lists_what_was_found(lira: Lira, tmp_path: Path) -> None:
    messages = [m for m in one_box_messages() if m[1] != "franka_msgs/FrankaState"]
    demo = write(tmp_path / "noee.bag", messages, "bag")

    assert_clean_failure(
        lira("learn", demo, "-o", tmp_path / "t.json"),
        1,
        "no end-effector found",
        "--ee",
        "/vrpn_client_node/box/pose",
    )


def test_an_ambiguous_end_effector_names_the_candidates_and_the_flag(
    lira: Lira, tmp_path: Path
) -> None:
    messages = one_box_messages()
    second = [
        ("/arm2/franka_states", *m[1:]) for m in messages if m[1] == "franka_msgs/FrankaState"
    ]
    demo = write(tmp_path / "two.bag", sorted(messages + second, key=lambda m: m[2]), "bag")

    assert_clean_failure(
        lira("learn", demo, "-o", tmp_path / "t.json"),
        1,
        "/arm2/franka_states",
        "/franka_state_controller/franka_states",
        "--ee",
    )
    task = tmp_path / "t.json"
    result = lira("learn", demo, "-o", task, "--ee", "/arm2/franka_states")
    assert result.exit_code == 0, result.stderr


def test_a_frame_flag_for_a_frame_never_recorded_is_refused(lira: Lira, tmp_path: Path) -> None:
    demo = one_box_demo(tmp_path / "d.bag")

    assert_clean_failure(
        lira("learn", demo, "--frame", "tf:shelf", "-o", tmp_path / "t.json"),
        1,
        "tf:shelf",
        "no TF frame 'shelf'",
    )
    assert_clean_failure(
        lira("learn", demo, "--frame", "/mocap/shelf", "-o", tmp_path / "t.json"),
        1,
        "/mocap/shelf",
        "no such topic",
    )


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


# --- Role resolution on its own ------------------------------------------------


def test_franka_ros1_roles_resolve_to_the_state_topic_the_gripper_topic_and_link0(
    tmp_path: Path,
) -> None:
    roles = resolve_roles(inventory(tmp_path), RoleSpec())

    assert roles == Roles(
        ee=Source("topic", "/franka_state_controller/franka_states"),
        # /joint_states carries the fingers too: the topic named like a gripper wins.
        gripper="/franka_gripper/joint_states",
        # FrankaState has no frame id: it is in the arm's link0.
        base="panda_link0",
        frames={
            "box": Source("topic", "/vrpn_client_node/box/pose"),
            "target": Source("topic", "/vrpn_client_node/target/pose"),
        },
    )


def test_ros2_roles_take_the_deepest_hand_frame_and_leave_the_robot_out(tmp_path: Path) -> None:
    roles = resolve_roles(inventory(tmp_path, "ros2_tf"), RoleSpec())

    assert roles.ee == Source("tf", "panda_hand_tcp")  # below panda_hand, also a hand frame
    assert roles.robot_tip == "panda_hand_tcp"
    assert roles.gripper == "/joint_states"
    assert roles.base == "panda_link0"
    # No link, hand or finger frame, and not the motion-capture world above the base.
    assert roles.frames == {"box": Source("tf", "box"), "target": Source("tf", "target")}
    assert roles.skipped == {}


def test_role_flags_name_the_sources_and_candidates_in_the_given_order(tmp_path: Path) -> None:
    spec = RoleSpec(
        ee="franka_state_controller/franka_states",
        gripper="/joint_states",
        frames=["goal=/vrpn_client_node/target/pose", "vrpn_client_node/box/pose", "tf:world"],
    )

    roles = resolve_roles(inventory(tmp_path), spec)

    assert roles.ee == Source("topic", "/franka_state_controller/franka_states")
    assert roles.gripper == "/joint_states"
    assert list(roles.frames) == ["goal", "box", "world"]
    assert roles.frames["goal"] == Source("topic", "/vrpn_client_node/target/pose")
    assert roles.frames["world"] == Source("tf", "world")


@pytest.mark.parametrize(
    ("spec", "fragments"),
    [
        (RoleSpec(gripper="/nope"), ["`gripper` /nope: no such topic", "topics here: "]),
        (
            RoleSpec(gripper="/vrpn_client_node/box/pose"),
            ["it is geometry_msgs/PoseStamped, not sensor_msgs/JointState"],
        ),
        (RoleSpec(ee="tf:shelf"), ["`ee` tf:shelf: no TF frame 'shelf'", "panda_link0, world"]),
        (RoleSpec(ee="/joint_states"), ["it is sensor_msgs/JointState, not a pose", "tf:FRAME"]),
        (
            RoleSpec(base="shelf"),
            ["`base` shelf: no such TF frame and not the frame of the end-effector (panda_link0)"],
        ),
        (
            RoleSpec(frames=["panda_link0=/vrpn_client_node/box/pose"]),
            ["'panda_link0' is the base frame, which is always a candidate"],
        ),
        (
            RoleSpec(frames=["a=/vrpn_client_node/box/pose", "a=/vrpn_client_node/target/pose"]),
            ["the name 'a' is given twice", "NAME=TOPIC"],
        ),
    ],
)
def test_a_flag_naming_what_is_not_there_is_refused_with_what_is(
    tmp_path: Path, spec: RoleSpec, fragments: list[str]
) -> None:
    inv = inventory(tmp_path)

    with pytest.raises(RoleError) as refused:
        resolve_roles(inv, spec)

    message = str(refused.value)
    assert message.startswith(f"{inv.path}: ")
    for fragment in fragments:
        assert fragment in message


def test_two_finger_joint_topics_not_named_like_a_gripper_are_ambiguous(tmp_path: Path) -> None:
    messages = [
        ("/fingers/joint_states", *m[1:]) if m[0] == "/franka_gripper/joint_states" else m
        for m in one_box_messages()
    ]
    inv = take_inventory(write(tmp_path / "two.bag", messages, "bag"))

    with pytest.raises(RoleError) as refused:
        resolve_roles(inv, RoleSpec())

    assert "several JointState topics carry finger joints" in str(refused.value)
    assert "(/fingers/joint_states, /joint_states)" in str(refused.value)
    assert "`gripper` TOPIC" in str(refused.value)
    assert resolve_roles(inv, RoleSpec(gripper="fingers/joint_states")).gripper == (
        "/fingers/joint_states"
    )


def test_sources_and_frame_names_are_spelled_as_on_the_command_line() -> None:
    assert Source.parse("tf:/panda_hand") == Source("tf", "panda_hand")
    assert str(Source.parse(" tf:panda_hand ")) == "tf:panda_hand"
    assert Source.parse("/mocap/box") == Source("topic", "/mocap/box")
    assert frame_name_for_topic("/vrpn_client_node/box1/pose") == "box1"
    assert frame_name_for_topic("/tracker/cup/odom") == "cup"
    assert frame_name_for_topic("/tracker/cup/odom", child_frame_id="/mug") == "mug"
    assert frame_name_for_topic("/pose") == "pose"


def test_every_missing_role_is_reported_at_once(lira: Lira, tmp_path: Path) -> None:
    messages = [
        m for m in CONVENTIONS["franka_ros1"](one_box_timeline()) if m[0].startswith("/vrpn")
    ]
    demo = write(tmp_path / "mocap_only.bag", messages, "bag")

    result = lira("learn", demo, "-o", tmp_path / "t.json")

    assert result.exit_code == 1
    assert "2 roles are missing" in result.stderr
    assert "no gripper found" in result.stderr
    assert "--gripper" in result.stderr
    assert "no end-effector found" in result.stderr
    assert "--ee" in result.stderr


def test_a_missing_gripper_and_a_wrong_base_are_reported_together(
    lira: Lira, tmp_path: Path
) -> None:
    messages = [
        m
        for m in CONVENTIONS["franka_ros1"](one_box_timeline())
        if "gripper" not in m[0] and m[0] != "/joint_states"
    ]
    demo = write(tmp_path / "no_gripper.bag", messages, "bag")

    result = lira("learn", demo, "-o", tmp_path / "t.json", "--base", "nowhere")

    assert result.exit_code == 1
    assert "2 roles are missing" in result.stderr
    assert "no gripper found" in result.stderr
    assert "--base nowhere" in result.stderr
