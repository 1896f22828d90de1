"""The paper's validation tasks as seeded simulations.

Each task has object layouts for its demonstrations and for new scenes, a
script the teacher performs, the convention and container it is recorded
in, and the correct answer (which frame each segment's goal depends on).
Poses are in the robot base frame; an object's frame is at its top centre.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..geometry.transforms import FloatArray, pair_frames, pq_from_transforms
from . import Container
from .conventions import CAMERA_IN_BASE, OPTICAL_IN_CAMERA, Msg, franka_ros1, ros2_tf
from .motion import Demonstrator, Timeline, pose, translate

Layout = dict[str, FloatArray]


#: Top-down grasp a little below an object's top.
def grasp_in(depth: float) -> FloatArray:
    """End-effector pose relative to an object frame for a top-down grasp ``depth`` below its top."""
    return pose(0.0, 0.0, -depth, 0.0, down=True)


HOME = pose(0.35, 0.0, 0.45, 0.0, down=True)


@dataclass
class Task:
    """A simulated task.

    Attributes:
        name: Folder name in ``sample_data``.
        title: What the teacher shows.
        base: The robot base frame name.
        container: Recording container of demonstrations and scene recordings.
        suffix: File suffix of a recording (``""`` for a bag directory).
        demos: Object layouts of the demonstrations.
        scenes: Object layouts of new scenes, by name.
        answer: Per segment, the candidate (frame names) the teacher means.
        perform: The teacher's script on a layout.
        record: Convention turning a timeline into messages.
        fixed: Frames the convention adds that never move (a camera on its
            mount), so that scene files name every frame a recording would.
    """

    name: str
    title: str
    base: str
    container: Container
    suffix: str
    demos: list[Layout]
    scenes: dict[str, Layout]
    answer: list[list[str]]
    perform: Callable[[Demonstrator, Layout], None]
    record: Callable[[Timeline], list[Msg]]
    fixed: Layout = field(default_factory=dict)

    def timeline(self, layout: Layout, seed: int, start: float) -> Timeline:
        """Simulate one demonstration."""
        teacher = Demonstrator(start, HOME, layout, np.random.default_rng(seed))
        teacher.hold(0.5)
        self.perform(teacher, layout)
        teacher.hold(0.5)
        return teacher.timeline()

    def still(self, layout: Layout, seed: int, start: float, duration: float = 1.0) -> Timeline:
        """A short recording of a scene with the robot at rest (a scene for ``lira query``)."""
        teacher = Demonstrator(start, HOME, layout, np.random.default_rng(seed))
        teacher.hold(duration)
        return teacher.timeline()


def scene_json(task: Task, layout: Layout) -> dict[str, Any]:
    """A scene file: every frame's pose in the base frame."""
    frames = {}
    for name, transform in {**layout, **task.fixed}.items():
        p, q = pq_from_transforms(transform[np.newaxis])
        frames[name] = {
            "position": [round(float(v), 6) for v in p[0]],
            "orientation": [round(float(v), 6) for v in q[0]],
        }
    return {"base_frame": task.base, "frames": frames}


# --- Cup on a coaster (Fig. 1-2) ---------------------------------------------

CUP_HEIGHT = 0.10


def _cup_layout(
    coaster: tuple[float, float, float],
    cup: tuple[float, float, float] | None,
    tray: tuple[float, float, float],
) -> Layout:
    cx, cy, cyaw = coaster
    layout = {"coaster": pose(cx, cy, 0.005, cyaw), "tray": pose(tray[0], tray[1], 0.012, tray[2])}
    if cup is None:
        layout["cup"] = pose(cx, cy, 0.005 + CUP_HEIGHT, cyaw)
    else:
        layout["cup"] = pose(cup[0], cup[1], CUP_HEIGHT, cup[2])
    return layout


def _cup_script(teacher: Demonstrator, layout: Layout) -> None:
    teacher.pick("cup", grasp_in(0.03), 0.065)
    teacher.place(layout["tray"] @ translate((0.0, 0.0, CUP_HEIGHT)) @ grasp_in(0.03))


CUP = Task(
    name="cup",
    title="pick the cup standing on a coaster and put it on the tray",
    base="panda_link0",
    container="mcap",
    suffix=".mcap",
    demos=[_cup_layout((0.50, -0.15, 0.3), None, (0.45, 0.25, 0.0))],
    scenes={
        "cup_moved": _cup_layout((0.50, -0.15, 0.3), (0.38, -0.02, -0.4), (0.45, 0.25, 0.0)),
        "all_moved": _cup_layout((0.60, -0.05, 0.0), (0.35, -0.20, 0.2), (0.40, 0.32, 0.5)),
        "tray_moved": _cup_layout((0.45, -0.25, 0.1), None, (0.58, 0.18, -0.3)),
    },
    answer=[["cup"], ["tray"]],
    perform=_cup_script,
    record=lambda tl: ros2_tf(tl, arm="panda", objects="tf_world"),
)


# --- Fruit sorting into crates (Fig. 4) --------------------------------------


def _fruit_layout(
    crates: list[tuple[float, float]],
    cucumber: tuple[float, float, float],
    apple: tuple[float, float],
) -> Layout:
    layout = {f"crate_{i + 1}": pose(x, y, 0.10, 0.0) for i, (x, y) in enumerate(crates)}
    layout["cucumber"] = pose(cucumber[0], cucumber[1], 0.04, cucumber[2])
    layout["apple"] = pose(apple[0], apple[1], 0.07, 0.0)
    return layout


CRATES = [(0.30, 0.35), (0.45, 0.35), (0.60, 0.35), (0.75, 0.35)]


def _fruit_script(teacher: Demonstrator, layout: Layout) -> None:
    teacher.pick("cucumber", grasp_in(0.02), 0.04)
    teacher.place(layout["crate_4"] @ translate((0.0, 0.0, 0.06)) @ grasp_in(0.0))
    teacher.pick("apple", grasp_in(0.035), 0.065)
    teacher.place(layout["crate_1"] @ translate((0.0, 0.0, 0.09)) @ grasp_in(0.0))


FRUIT = Task(
    name="fruit",
    title="sort a cucumber into crate_4 and an apple into crate_1 (four crates)",
    base="fr3_link0",
    container="rosbag2-zstd",
    suffix="",
    demos=[_fruit_layout(CRATES, (0.45, -0.20, 0.4), (0.60, -0.10))],
    scenes={
        "crates_shuffled": _fruit_layout(
            [(0.75, 0.35), (0.30, 0.35), (0.60, 0.20), (0.40, 0.20)],
            (0.50, -0.25, -0.2),
            (0.35, -0.15),
        ),
        "crates_moved_again": _fruit_layout(
            [(0.35, 0.25), (0.70, 0.30), (0.55, 0.40), (0.55, 0.20)],
            (0.40, -0.22, 0.7),
            (0.65, -0.20),
        ),
    },
    answer=[["cucumber"], ["crate_4"], ["apple"], ["crate_1"]],
    perform=_fruit_script,
    record=lambda tl: ros2_tf(
        tl, arm="fr3", objects="mocap_topics", tf_rate=25.0, object_rate=25.0
    ),
)


# --- Box stacking (Fig. 6) ----------------------------------------------------

BOX = 0.05


def _box_layout(
    stack: tuple[float, float, float],
    black: tuple[float, float, float],
    orange: tuple[float, float, float] | None = None,
) -> Layout:
    x, y, yaw = stack
    layout = {"box_green": pose(x, y, BOX, yaw)}
    if orange is None:
        layout["box_orange"] = pose(x, y, 2 * BOX, yaw)
    else:
        layout["box_orange"] = pose(orange[0], orange[1], BOX, orange[2])
    layout["box_black"] = pose(black[0], black[1], BOX, black[2])
    return layout


def _box_script(teacher: Demonstrator, layout: Layout) -> None:
    teacher.pick("box_black", grasp_in(0.02), BOX)
    teacher.place(layout["box_orange"] @ translate((0.0, 0.0, BOX)) @ grasp_in(0.02))


BOXES = Task(
    name="boxes",
    title="put the black box on top of the orange box (which stands on the green one)",
    base="panda_link0",
    container="bag-lz4",
    suffix=".bag",
    demos=[
        _box_layout((0.50, 0.10, 0.0), (0.40, -0.20, 0.2)),
        _box_layout((0.58, 0.20, 0.5), (0.35, -0.12, -0.3)),
    ],
    scenes={
        "stack_moved": _box_layout((0.42, 0.25, -0.4), (0.55, -0.18, 0.1)),
        "stack_broken": _box_layout(
            (0.45, 0.15, 0.0), (0.40, -0.22, 0.0), orange=(0.62, 0.05, 0.3)
        ),
        "broken_again": _box_layout(
            (0.60, 0.22, 0.2), (0.35, -0.10, 0.4), orange=(0.40, 0.20, -0.2)
        ),
    },
    answer=[["box_black"], ["box_orange"]],
    perform=_box_script,
    record=franka_ros1,
)


# --- Cucumber between the edges of a box (Appendix A) -------------------------


def _edges_layout(
    center: tuple[float, float], width: float, yaw: float, cucumber: tuple[float, float, float]
) -> Layout:
    cx, cy = center
    dx, dy = 0.5 * width * np.cos(yaw), 0.5 * width * np.sin(yaw)
    return {
        "box_left": pose(cx - dx, cy - dy, 0.06, yaw),
        "box_right": pose(cx + dx, cy + dy, 0.06, yaw),
        "cucumber": pose(cucumber[0], cucumber[1], 0.03, cucumber[2]),
    }


def _between_script(teacher: Demonstrator, layout: Layout) -> None:
    teacher.pick("cucumber", grasp_in(0.015), 0.035)
    left, right = layout["box_left"][:3, 3], layout["box_right"][:3, 3]
    pair2base, _ = pair_frames(left[np.newaxis], right[np.newaxis])
    middle = pair2base[0] @ pose(
        0.5 * float(np.linalg.norm(right - left)), 0.0, -0.02, 0.0, down=True
    )
    teacher.place(middle)


BETWEEN = Task(
    name="cucumber_box",
    title="put a cucumber in the middle of a box, between tags on its two edges (learn with --pairs)",
    base="panda_link0",
    container="rosbag2-mcap",
    suffix="",
    demos=[_edges_layout((0.50, 0.15), 0.20, 0.1, (0.40, -0.20, 0.5))],
    scenes={
        "bigger_box": _edges_layout((0.48, 0.10), 0.34, -0.2, (0.35, -0.22, 0.0)),
        "other_box": _edges_layout((0.55, 0.20), 0.26, 0.4, (0.42, -0.18, 0.9)),
    },
    answer=[["cucumber"], ["box_left", "box_right"]],
    perform=_between_script,
    record=lambda tl: ros2_tf(tl, arm="panda", objects="apriltag", object_rate=15.0),
    fixed={
        "camera_link": CAMERA_IN_BASE,
        "camera_color_optical_frame": CAMERA_IN_BASE @ OPTICAL_IN_CAMERA,
    },
)

# --- The user study: stacking pairs of six boxes (section 4.2) ------------------

#: Places on the table, a 2 x 3 grid in front of the robot.
GRID = [(0.40, -0.20), (0.55, -0.20), (0.40, 0.0), (0.55, 0.0), (0.40, 0.20), (0.55, 0.20)]


def _six_boxes(order: tuple[int, ...], yaw: float = 0.0) -> Layout:
    """``box_1`` .. ``box_6`` on the grid places ``order`` (one per box)."""
    return {
        f"box_{n}": pose(GRID[place][0], GRID[place][1], BOX, yaw)
        for n, place in enumerate(order, start=1)
    }


#: How far a grasped box must stand from a stack already built: the Panda hand is 20 cm
#: across along its fingers' axis and 4.3 cm above their tips, so at a grasp (2 cm into a
#: box on the table) it passes over a single box but not over a stack. Its half length and
#: a box's half diagonal, whatever the yaws.
HAND_CLEARANCE = 0.14
#: The stacks standing when each box is grasped, in the order the task stacks them.
_STACKS_AT_GRASP = {"box_3": ("box_2",), "box_5": ("box_2", "box_4")}


def random_stacking(
    rng: np.random.Generator, spacing: float = 0.12, free: tuple[float, float] | None = None
) -> Layout:
    """A random scene of the six boxes: each on the table within the grid's reach (x 0.35 to
    0.60 m, y -0.25 to 0.25 m), turned up to 0.3 rad, every two at least ``spacing`` apart
    (the open fingers reach 4 cm beyond a box's centre either side), and a box to be grasped
    at least :data:`HAND_CLEARANCE` from the stacks built before it; ``free``: a place on
    the table (x, y) kept that far from every box, for a box to be put down there."""

    def apart(a: str, b: str) -> float:
        near = b in _STACKS_AT_GRASP.get(a, ()) or a in _STACKS_AT_GRASP.get(b, ())
        return HAND_CLEARANCE if near else spacing

    names = [f"box_{n}" for n in range(1, 7)]
    places: dict[str, tuple[float, float]] = {}
    tries = 0
    while len(places) < len(names):
        tries += 1
        if tries % 1000 == 0:
            places = {}  # boxed in: start again
        name = names[len(places)]
        x, y = float(rng.uniform(0.35, 0.60)), float(rng.uniform(-0.25, 0.25))
        clear = free is None or np.hypot(x - free[0], y - free[1]) >= HAND_CLEARANCE
        if clear and all(
            np.hypot(x - u, y - v) >= apart(name, other) for other, (u, v) in places.items()
        ):
            places[name] = (x, y)
    yaws = rng.uniform(-0.3, 0.3, len(names))
    return {
        name: pose(x, y, BOX, float(yaw))
        for (name, (x, y)), yaw in zip(places.items(), yaws, strict=True)
    }


def _stacking_script(teacher: Demonstrator, layout: Layout) -> None:
    for top, bottom in (("box_1", "box_2"), ("box_3", "box_4"), ("box_5", "box_6")):
        teacher.pick(top, grasp_in(0.02), BOX)
        teacher.place(layout[bottom] @ translate((0.0, 0.0, BOX)) @ grasp_in(0.02))


STACKING = Task(
    name="stacking",
    title="put box 1 on box 2, box 3 on box 4 and box 5 on box 6 (the paper's user study)",
    base="panda_link0",
    container="mcap",
    suffix=".mcap",
    demos=[_six_boxes((0, 1, 2, 3, 4, 5))],
    # Scenarios 2 to 4 of the study: the boxes rearranged after each one, in a fixed order.
    scenes={
        "scenario_2": _six_boxes((5, 2, 1, 4, 3, 0)),
        "scenario_3": _six_boxes((2, 5, 0, 3, 4, 1)),
        "scenario_4": _six_boxes((4, 3, 5, 0, 1, 2)),
    },
    answer=[["box_1"], ["box_2"], ["box_3"], ["box_4"], ["box_5"], ["box_6"]],
    perform=_stacking_script,
    record=lambda tl: ros2_tf(tl, arm="panda", objects="mocap_topics"),
)

TASKS = {task.name: task for task in (CUP, FRUIT, BOXES, BETWEEN, STACKING)}
