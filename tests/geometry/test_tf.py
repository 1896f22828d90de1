"""The TF tree: poses between any two frames, composed along the chain, never across a gap."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from lira_cli.errors import DataError
from lira_cli.geometry.tf import TfEdge, TfTree
from lira_cli.geometry.tracks import Gap, PoseTrack
from lira_cli.geometry.transforms import FloatArray, invert_transforms, transforms_from_pq

QUARTER_TURN = Rotation.from_euler("z", 90, degrees=True).as_quat()
NO_TURN = np.array([0.0, 0.0, 0.0, 1.0])


def static(parent: str, child: str, position: tuple[float, float, float]) -> TfEdge:
    return TfEdge(parent, child, PoseTrack.constant(np.array(position), NO_TURN), 1)


def moving(parent: str, child: str, times: list[float], xs: list[float]) -> TfEdge:
    """``child`` turned a quarter about z, sliding along x in ``parent``."""
    n = len(times)
    positions = np.c_[xs, np.zeros(n), np.zeros(n)]
    return TfEdge(
        parent, child, PoseTrack(np.array(times), positions, np.tile(QUARTER_TURN, (n, 1))), n
    )


def tree(*edges: TfEdge) -> TfTree:
    return TfTree({e.child: e for e in edges})


def say_gap(edge: TfEdge, gap: Gap) -> str:
    return f"{edge.parent} -> {edge.child}: {gap.describe(0.0)}"


def pose(position: tuple[float, float, float], quat: FloatArray = NO_TURN) -> FloatArray:
    """One ``(4, 4)`` transform."""
    return transforms_from_pq(np.array(position), quat).reshape(4, 4)


# world -> base (static) -> arm (moving) -> tool (static); world -> table (static)
CHAIN = tree(
    static("world", "base", (1.0, 0.0, 0.0)),
    moving("base", "arm", [0.0, 1.0, 2.0], [0.0, 1.0, 2.0]),
    static("arm", "tool", (0.0, 0.5, 0.0)),
    static("world", "table", (0.0, 2.0, 0.0)),
)


def test_the_tree_knows_parents_ancestors_and_connections() -> None:
    assert CHAIN.frames == ["arm", "base", "table", "tool", "world"]
    assert CHAIN.parent("tool") == "arm"
    assert CHAIN.parent("world") is None
    assert CHAIN.ancestors("tool") == ["arm", "base", "world"]
    assert CHAIN.root("tool") == "world"
    assert CHAIN.is_descendant("tool", "base")
    assert not CHAIN.is_descendant("base", "tool")
    assert CHAIN.connected("tool", "table")
    assert not CHAIN.connected("tool", "shelf")
    assert "shelf" not in CHAIN
    assert CHAIN.is_static_between("table", "base")
    assert not CHAIN.is_static_between("tool", "base")
    times = CHAIN.dynamic_times("tool", "table")
    assert times is not None
    assert times.tolist() == [0.0, 1.0, 2.0]


def test_transforms_compose_along_the_chain() -> None:
    tool2world = CHAIN.transforms("tool", "world", np.array([0.5, 2.0]), 1.5, say_gap)

    # tool2world = base2world @ arm2base(t) @ tool2arm; arm2base slides to x = t.
    for i, x in enumerate([0.5, 2.0]):
        expected = pose((1.0, 0.0, 0.0)) @ pose((x, 0.0, 0.0), QUARTER_TURN) @ pose((0.0, 0.5, 0.0))
        assert np.allclose(tool2world[i], expected)
    # The quarter turn carries the tool's 0.5 m along y of the arm onto -x of the world.
    assert np.allclose(tool2world[:, :3, 3], [[1.0, 0.0, 0.0], [2.5, 0.0, 0.0]])


def test_transforms_between_branches_go_through_the_common_ancestor() -> None:
    times = np.array([1.0])

    tool2table = CHAIN.transforms("tool", "table", times, 1.5, say_gap)
    table2tool = CHAIN.transforms("table", "tool", times, 1.5, say_gap)

    tool2world = CHAIN.transforms("tool", "world", times, 1.5, say_gap)
    assert np.allclose(
        tool2table[0], invert_transforms(pose((0.0, 2.0, 0.0))[None])[0] @ tool2world[0]
    )
    assert np.allclose(table2tool @ tool2table, np.eye(4))
    assert np.allclose(CHAIN.transforms("arm", "arm", np.zeros(3), 1.5, say_gap), np.eye(4))


def test_a_gap_longer_than_max_gap_is_not_bridged() -> None:
    gappy = tree(
        static("world", "base", (0.0, 0.0, 0.0)),
        moving("base", "arm", [0.0, 0.1, 1.0, 1.1], [0.0, 0.1, 1.0, 1.1]),
    )

    bridged = gappy.transforms("arm", "world", np.array([0.5]), 1.0, say_gap)
    assert bridged[0, 0, 3] == pytest.approx(0.5)

    with pytest.raises(DataError) as refused:
        gappy.transforms("arm", "world", np.array([0.05, 0.5]), 0.5, say_gap)
    assert str(refused.value) == "base -> arm: no sample between 0.100 s and 1.000 s (0.900 s)"


def test_frames_in_two_trees_are_not_connected() -> None:
    two = tree(static("world", "base", (0.0, 0.0, 0.0)), static("lab", "lamp", (1.0, 0.0, 0.0)))

    with pytest.raises(DataError, match="the TF tree does not connect 'lamp' to 'base'"):
        two.transforms("lamp", "base", np.array([0.0]), 0.5, say_gap)
