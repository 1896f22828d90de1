"""The TF tree of a recording: frames, parents, and poses between any two frames.

An edge ``parent -> child`` holds the pose of the child in the parent
(``child2parent``). Static edges (``/tf_static``) hold at all times; dynamic
edges are interpolated, never across a gap longer than the tolerance.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..arrays import distinct
from ..errors import DataError
from .tracks import Gap, PoseTrack
from .transforms import FloatArray, identity_transforms, invert_transforms


@dataclass(frozen=True)
class TfEdge:
    """The pose of ``child`` in ``parent`` over time."""

    parent: str
    child: str
    track: PoseTrack
    count: int


@dataclass
class TfTree:
    """Frames connected by TF edges; each frame has at most one parent."""

    edges: dict[str, TfEdge] = field(default_factory=dict)

    @property
    def frames(self) -> list[str]:
        """Every frame named by an edge, sorted."""
        names = set(self.edges) | {e.parent for e in self.edges.values()}
        return sorted(names)

    def __contains__(self, frame: str) -> bool:
        return frame in self.edges or any(e.parent == frame for e in self.edges.values())

    def parent(self, frame: str) -> str | None:
        """The parent of ``frame``, None for a root or an unknown frame."""
        edge = self.edges.get(frame)
        return edge.parent if edge else None

    def ancestors(self, frame: str) -> list[str]:
        """``frame``'s parent, grandparent, ... up to the root (cycles are cut)."""
        chain: list[str] = []
        current = self.parent(frame)
        while current is not None and current not in chain and current != frame:
            chain.append(current)
            current = self.parent(current)
        return chain

    def root(self, frame: str) -> str:
        """The root of the tree ``frame`` belongs to."""
        chain = self.ancestors(frame)
        return chain[-1] if chain else frame

    def is_descendant(self, frame: str, of: str) -> bool:
        """True when ``of`` is a proper ancestor of ``frame``."""
        return of in self.ancestors(frame)

    def connected(self, a: str, b: str) -> bool:
        """True when a path of edges joins ``a`` and ``b``."""
        return a == b or (a in self and b in self and self.root(a) == self.root(b))

    def _edges_up(self, frame: str, stop: str) -> list[TfEdge]:
        edges = []
        current = frame
        while current != stop:
            edge = self.edges[current]
            edges.append(edge)
            current = edge.parent
        return edges

    def _lowest_common_ancestor(self, a: str, b: str) -> str:
        up_a = [a, *self.ancestors(a)]
        up_b = {b, *self.ancestors(b)}
        return next(f for f in up_a if f in up_b)

    def dynamic_times(self, source: str, target: str) -> FloatArray | None:
        """Sample times of every dynamic edge between two frames, None when all are static."""
        lca = self._lowest_common_ancestor(source, target)
        edges = self._edges_up(source, lca) + self._edges_up(target, lca)
        times = [e.track.times for e in edges if not e.track.static]
        return distinct(np.concatenate(times)) if times else None

    def is_static_between(self, source: str, target: str) -> bool:
        """True when every edge between the two frames is static."""
        return self.dynamic_times(source, target) is None

    def transforms(
        self,
        source: str,
        target: str,
        times: FloatArray,
        max_gap: float,
        on_gap: Callable[[TfEdge, Gap], str],
    ) -> FloatArray:
        """``(n, 4, 4)`` ``source2target`` at ``times``.

        Args:
            source: Frame whose pose is wanted.
            target: Frame to express it in.
            times: ``(n,)`` query times.
            max_gap: Longest stretch without samples an edge may be bridged over.
            on_gap: Builds the error message from the edge and its gap.

        Raises:
            DataError: The frames are not connected, or an edge has a gap.
        """
        n = len(times)
        if source == target:
            return identity_transforms(n)
        if not self.connected(source, target):
            msg = f"the TF tree does not connect {source!r} to {target!r}"
            raise DataError(msg)
        lca = self._lowest_common_ancestor(source, target)
        source2lca = self._compose(self._edges_up(source, lca), times, max_gap, on_gap)
        target2lca = self._compose(self._edges_up(target, lca), times, max_gap, on_gap)
        return np.asarray(invert_transforms(target2lca) @ source2lca, dtype=np.float64)

    @staticmethod
    def _compose(
        edges: list[TfEdge], times: FloatArray, max_gap: float, on_gap: Callable[[TfEdge, Gap], str]
    ) -> FloatArray:
        # edges run from the frame up to the ancestor: frame2ancestor = p2a @ ... @ frame2p
        result = identity_transforms(len(times))
        for edge in edges:
            gap = edge.track.find_gap(times, max_gap)
            if gap is not None:
                raise DataError(on_gap(edge, gap))
            result = np.asarray(edge.track.transforms_at(times) @ result, dtype=np.float64)
        return result
