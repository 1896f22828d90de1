"""What the 3D panel draws, as Foxglove SceneUpdates: objects, candidates, groups, captions, paths.

Each update first deletes every entity of its topic and then adds the new
ones, in the file with a lifetime (the segment's or the demonstration's
span), so a topic shows one segment (or one demonstration) at a time: played
through, each update replaces the last; after a seek, the viewer replays the
last update before the new time and the lifetime drops it once its span is
over. Live there is no lifetime: each update replaces the last, and nothing
expires by a clock that follows the messages.

Labels are placed once per segment over all of its topics: labels whose
anchors lie within :data:`MERGE` of each other become one label of several
lines, and labels side by side are stacked one over the other
(:func:`stack_labels`), so no two texts are drawn on top of each other."""

from __future__ import annotations

import functools
import importlib
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..geometry.transforms import FloatArray

RGBA = tuple[float, float, float, float]
SECOND = 1_000_000_000
#: Labels closer than this (m) are merged into one.
MERGE = 0.05
#: Labels closer than this across (m) are stacked one over the other, a line this high (m).
BESIDE, LINE = 0.25, 0.03
#: At most this many labels a segment (the first in order: valid goals by rank).
MAX_LABELS = 40
#: At most this many lines in a merged label; the rest are counted.
MAX_LINES = 6
#: Side (m) of the box drawn at each frame.
OBJECT_SIZE = 0.03
IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])
UP = np.array([0.0, 0.0, 1.0])
#: Labels of goals float this high (m) above the goal: over its arrow, which comes from above.
OVER = 0.1

GREY: RGBA = (0.55, 0.55, 0.55, 0.7)
WHITE: RGBA = (1.0, 1.0, 1.0, 1.0)
PROPOSED: RGBA = (0.15, 0.45, 1.0, 1.0)
#: Text in the proposed colour, light enough that the viewers draw it on black.
PROPOSED_TEXT: RGBA = (0.45, 0.75, 1.0, 1.0)
#: The colour an object's name calls for (``box_green``), else a neutral one.
NAMED_COLORS: dict[str, RGBA] = {
    "black": (0.12, 0.12, 0.12, 0.9),
    "white": (0.92, 0.92, 0.92, 0.9),
    "red": (0.85, 0.15, 0.15, 0.9),
    "green": (0.15, 0.65, 0.25, 0.9),
    "blue": (0.15, 0.35, 0.85, 0.9),
    "orange": (1.0, 0.55, 0.1, 0.9),
    "yellow": (0.95, 0.85, 0.1, 0.9),
    "purple": (0.55, 0.25, 0.75, 0.9),
}
OBJECT: RGBA = (0.6, 0.65, 0.75, 0.9)
PALETTE: list[RGBA] = [
    (0.2, 0.6, 1.0, 1.0),
    (1.0, 0.5, 0.1, 1.0),
    (0.3, 0.8, 0.3, 1.0),
    (0.8, 0.3, 0.8, 1.0),
]


@functools.cache
def m() -> Any:
    """The SDK's message classes."""
    return importlib.import_module("foxglove.messages")


def stamp(ns: int) -> Any:
    return m().Timestamp(sec=ns // SECOND, nsec=ns % SECOND)


def duration(ns: int) -> Any:
    return m().Duration(sec=ns // SECOND, nsec=ns % SECOND)


def pose(position: FloatArray, quaternion: FloatArray = IDENTITY) -> Any:
    x, y, z = (float(v) for v in position)
    qx, qy, qz, qw = (float(v) for v in quaternion)
    return m().Pose(
        position=m().Vector3(x=x, y=y, z=z), orientation=m().Quaternion(x=qx, y=qy, z=qz, w=qw)
    )


def color(rgba: RGBA) -> Any:
    r, g, b, a = rgba
    return m().Color(r=r, g=g, b=b, a=a)


def object_color(name: str) -> RGBA:
    """The colour a frame's name says (``box_green`` is green), else a neutral blue-grey."""
    words = name.lower().replace("-", "_").split("_")
    return next((NAMED_COLORS[w] for w in words if w in NAMED_COLORS), OBJECT)


def rank_color(rank: int | None, count: int) -> RGBA:
    """Green for the best ranked valid candidate, towards yellow for the last; grey when eliminated."""
    if rank is None:
        return GREY
    t = 0.0 if count <= 1 else (rank - 1) / (count - 1)
    return (0.1 + 0.8 * t, 0.75, 0.2 * (1 - t), 1.0)


def text(position: FloatArray, words: str, rgba: RGBA, size: float = 13.0) -> Any:
    """A label that faces the camera and keeps its size on screen."""
    return m().TextPrimitive(
        pose=pose(position),
        billboard=True,
        font_size=size,
        scale_invariant=True,
        color=color(rgba),
        text=words,
    )


@dataclass
class Label:
    """A label asked for: where, what, its colour, and the topic kind that draws it."""

    anchor: FloatArray
    words: str
    rgba: RGBA
    kind: str
    #: Lower comes first in a merged label.
    order: int = 0


def merge_labels(labels: list[Label]) -> list[Label]:
    """Labels within :data:`MERGE` of a cluster's first label, as one label each.

    At most :data:`MAX_LABELS`, the first in ``order`` (valid goals by rank, then the
    rest): a segment with thousands of candidates names the best, not every one. The
    clusters are found on a grid of :data:`MERGE` cells, in time linear in the labels.
    """
    clusters: list[list[Label]] = []
    cells: dict[tuple[int, ...], list[int]] = {}
    ordered = sorted(labels, key=lambda lb: lb.order)
    grid = np.floor(np.array([lb.anchor for lb in ordered]).reshape(-1, 3) / MERGE).astype(int)
    around = [(dx, dy, dz) for dx in (-1, 0, 1) for dy in (-1, 0, 1) for dz in (-1, 0, 1)]
    for label, (cx, cy, cz) in zip(ordered, grid.tolist(), strict=True):
        near = [i for dx, dy, dz in around for i in cells.get((cx + dx, cy + dy, cz + dz), ())]
        found = next(
            (
                i
                for i in near
                if float(np.linalg.norm(label.anchor - clusters[i][0].anchor)) < MERGE
            ),
            None,
        )
        if found is not None:
            clusters[found].append(label)
        elif len(clusters) < MAX_LABELS:
            cells.setdefault((cx, cy, cz), []).append(len(clusters))
            clusters.append([label])
    merged = []
    for cluster in clusters:
        lines = [c.words for c in cluster]
        if len(lines) > MAX_LINES:
            lines = [*lines[: MAX_LINES - 1], f"(+{len(lines) - MAX_LINES + 1} more)"]
        top = max(float(c.anchor[2]) for c in cluster)
        anchor = np.array([*np.mean([c.anchor[:2] for c in cluster], axis=0), top])
        first = cluster[0]
        merged.append(Label(anchor, "\n".join(lines), first.rgba, first.kind, first.order))
    return merged


def update(entities: list[dict[str, Any]], ns: int, lifetime: int | None) -> Any:
    """A SceneUpdate that clears its topic, then adds ``entities`` living ``lifetime`` ns.

    ``entities`` are the keyword arguments of each SceneEntity (see :func:`entity`).
    """
    msg = m()
    deletions = [msg.SceneEntityDeletion(timestamp=stamp(ns), type=msg.SceneEntityDeletionType.All)]
    life = {} if lifetime is None else {"lifetime": duration(lifetime)}
    return msg.SceneUpdate(
        deletions=deletions, entities=[msg.SceneEntity(**e, **life) for e in entities]
    )


def entity(
    entity_id: str, frame: str, ns: int, *, locked: bool = False, **primitives: Any
) -> dict[str, Any]:
    """One SceneEntity in ``frame`` (moving with the frame when ``locked``), as keywords."""
    return {
        "timestamp": stamp(ns), "frame_id": frame, "id": entity_id, "frame_locked": locked,
        **primitives,
    }  # fmt: skip


def objects(frames: list[str], base: str, ns: int) -> Any:
    """A small box at each frame, with its name under it, moving with the frame."""
    found = []
    for name in frames:
        shape: dict[str, Any] = {}
        if name == base:
            shape["spheres"] = [
                m().SpherePrimitive(
                    pose=pose(np.zeros(3)),
                    size=m().Vector3(x=0.05, y=0.05, z=0.05),
                    color=color(GREY),
                )
            ]
        else:
            size = m().Vector3(x=OBJECT_SIZE, y=OBJECT_SIZE, z=OBJECT_SIZE)
            shape["cubes"] = [
                m().CubePrimitive(
                    pose=pose(np.zeros(3)), size=size, color=color(object_color(name))
                )
            ]
        below = -0.055 if name == base else -0.04
        label = text(np.array([0.0, 0.0, below]), name, WHITE, 12.0)
        found.append(entity(f"object/{name}", name, ns, locked=True, texts=[label], **shape))
    return update(found, ns, None)


#: Rotates an arrow (which points along its pose's x) onto the goal's z axis, the approach.
_X_TO_Z = np.array([0.0, -np.sqrt(0.5), 0.0, np.sqrt(0.5)])


def _quat_multiply(a: FloatArray, b: FloatArray) -> FloatArray:
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return np.array(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ]
    )


def _tails(positions: FloatArray, quaternions: FloatArray, length: float) -> FloatArray:
    """Where arrows of ``length`` along each goal's z axis start to end at the goals (n x 3)."""
    x, y, z, w = (quaternions[:, i] for i in range(4))
    axis = np.stack([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)], axis=1)
    return np.asarray(positions - axis * length)


def arrow(
    position: FloatArray,
    quaternion: FloatArray,
    rgba: RGBA,
    scale: float = 1.0,
    tail: FloatArray | None = None,
) -> Any:
    """An arrow along the goal's approach (z) axis that ends at the goal, as the gripper comes in.

    ``tail``: where it starts, when computed for many arrows at once (:func:`_tails`).
    """
    shaft, head = 0.06 * scale, 0.02 * scale
    if tail is None:
        tail = _tails(position[None], quaternion[None], shaft + head)[0]
    return m().ArrowPrimitive(
        pose=pose(tail, _quat_multiply(quaternion, _X_TO_Z)),
        shaft_length=shaft,
        shaft_diameter=0.006 * scale,
        head_length=head,
        head_diameter=0.014 * scale,
        color=color(rgba),
    )


def _line(points: list[FloatArray], rgba: RGBA, thickness: float = 0.003) -> Any:
    msg = m()
    return msg.LinePrimitive(
        type=msg.LinePrimitiveLineType.LineStrip,
        pose=pose(np.zeros(3)),
        thickness=thickness,
        points=[msg.Point3(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in points],
        color=color(rgba),
    )


def stack_labels(labels: list[Label]) -> list[tuple[Label, float]]:
    """Each label with the height (m) it is drawn at: raised over any label it would cover.

    A label covers another when their anchors are within :data:`BESIDE` of each other
    across and their lines (:data:`LINE` high each) overlap in height, as they would on
    screen from the layout's camera.
    """
    placed: list[tuple[Label, float, float]] = []
    for label in sorted(labels, key=lambda lb: (float(lb.anchor[2]), lb.order)):
        height = LINE * (label.words.count("\n") + 1)
        z = float(label.anchor[2])
        moved = True
        while moved:
            moved = False
            for other, oz, oh in placed:
                near = float(np.linalg.norm(other.anchor[:2] - label.anchor[:2])) < BESIDE
                if near and z < oz + oh and oz < z + height:
                    z, moved = oz + oh, True
        placed.append((label, z, height))
    return [(label, z) for label, z, _ in placed]


def label_entities(
    labels: list[Label], base: str, ns: int
) -> tuple[dict[str, dict[str, Any]], float]:
    """The merged labels, stacked so none covers another, one entity per topic kind; their top.

    A label raised above its anchor hangs on a thin line down to it.
    """
    texts: dict[str, list[Any]] = {}
    lines: dict[str, list[Any]] = {}
    top = -np.inf
    for label, z in stack_labels(merge_labels(labels)):
        top = max(top, z + LINE * (label.words.count("\n") + 1))
        at = np.array([label.anchor[0], label.anchor[1], z])
        texts.setdefault(label.kind, []).append(text(at, label.words, label.rgba))
        if z - float(label.anchor[2]) > 1e-6:
            lines.setdefault(label.kind, []).append(
                _line([label.anchor, at], (0.6, 0.6, 0.6, 0.8), 0.001)
            )
    found = {
        kind: entity("labels", base, ns, texts=kind_texts, lines=lines.get(kind, []))
        for kind, kind_texts in texts.items()
    }
    return found, float(top)


def candidate_entities(
    segment: Any, base: str, ns: int
) -> tuple[list[dict[str, Any]], list[Label]]:
    """An arrow per candidate goal (a line between a pair's frames), and the labels they ask for."""
    count = sum(1 for g in segment.goals if g.valid)
    found, labels = [], []
    goals = segment.goals
    tails = _tails(
        np.array([g.position for g in goals]).reshape(-1, 3),
        np.array([g.quaternion for g in goals]).reshape(-1, 4),
        0.08,
    )
    for goal, tail in zip(goals, tails, strict=True):
        rgba = rank_color(goal.rank, count)
        name = "+".join(goal.frames)
        lines = [_line(list(goal.origins), rgba)] if len(goal.origins) == 2 else []
        found.append(
            entity(
                f"candidate{goal.index}", base, ns,
                arrows=[arrow(goal.position, goal.quaternion, rgba, tail=tail)],
                lines=lines,
                metadata=[
                    m().KeyValuePair(key="frames", value=name),
                    m().KeyValuePair(key="status", value="valid" if goal.valid else "eliminated"),
                ],
            )
        )  # fmt: skip
        words = f"#{goal.rank} {name}" if goal.valid else f"{name}: {goal.reason or 'eliminated'}"
        order = goal.rank if goal.rank is not None else 1000 + goal.index
        labels.append(
            Label(
                goal.position + UP * OVER, words, rgba if goal.valid else GREY, "candidates", order
            )
        )
    return found, labels


def group_entities(
    segment: Any, radius: float, base: str, ns: int, executed: str
) -> tuple[list[dict[str, Any]], list[Label]]:
    """A sphere of the grouping radius per group, and the goal lira executes as a big blue arrow."""
    found, labels = [], []
    for i, group in enumerate(segment.groups):
        rgba = (0.15, 0.45, 1.0, 0.3) if group.proposed else (0.9, 0.5, 0.1, 0.2)
        sphere = m().SpherePrimitive(
            pose=pose(group.position, group.quaternion),
            size=m().Vector3(x=2 * radius, y=2 * radius, z=2 * radius),
            color=color(rgba),
        )
        found.append(entity(f"group{i}", base, ns, spheres=[sphere]))
        members = ", ".join("+".join(f) for f in group.members)
        words = f"proposed: {members}" if group.proposed else f"group: {members}"
        anchor = group.position + UP * OVER
        labels.append(Label(anchor, words, PROPOSED_TEXT if group.proposed else (1.0, 0.6, 0.2, 1.0),
                            "groups", -10 if group.proposed else -5))  # fmt: skip
    if segment.executed is not None:
        position, quaternion = segment.executed
        found.append(
            entity("executed", base, ns, arrows=[arrow(position, quaternion, PROPOSED, 1.3)])
        )
        labels.append(Label(position + UP * OVER, executed, PROPOSED_TEXT, "groups", -20))
    return found, labels


def caption(words: str, at: FloatArray, base: str, ns: int) -> dict[str, Any]:
    """The segment's line (what it is, the question and the answer) above the scene."""
    return entity("caption", base, ns, texts=[text(at, words, WHITE, 15.0)])


def path(demo: Any, base: str, ns: int, number: int, lifetime: int) -> Any:
    """A demonstration's end-effector path (a colour per segment), its grasps and releases, the ee."""
    msg = m()
    points = [msg.Point3(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in demo.ee[:, :3, 3]]
    colors = [color(PALETTE[(int(s) - 1) % len(PALETTE)]) for s in demo.segment_of]
    line = msg.LinePrimitive(
        type=msg.LinePrimitiveLineType.LineStrip,
        pose=pose(np.zeros(3)),
        thickness=0.004,
        points=points,
        colors=colors,
    )
    spheres, labels = [], []
    for _, kind, position in demo.events:
        rgba: RGBA = (0.9, 0.2, 0.2, 1.0) if kind == "grasp" else (0.2, 0.8, 0.3, 1.0)
        spheres.append(
            msg.SpherePrimitive(
                pose=pose(position), size=msg.Vector3(x=0.02, y=0.02, z=0.02), color=color(rgba)
            )
        )
        labels.append(Label(position, kind, rgba, "path"))
    texts = [text(lb.anchor + UP * 0.03, lb.words, lb.rgba) for lb in merge_labels(labels)]
    ee = msg.SpherePrimitive(
        pose=pose(np.zeros(3)), size=msg.Vector3(x=0.025, y=0.025, z=0.025), color=color(PROPOSED)
    )
    found = [
        entity(f"demo{number}/path", base, ns, lines=[line], spheres=spheres, texts=texts),
        # The end-effector as a blue ball, unlabelled: its frame turns with the gripper, so a
        # label would land anywhere, mostly on the name of the object it holds.
        entity("ee", "ee", ns, locked=True, spheres=[ee]),
    ]  # fmt: skip
    return update(found, ns, lifetime)
