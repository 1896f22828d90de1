"""Samples of one stream kept as arrays, handed back in the order they lie in the file.

Messages reach an accumulator in blocks (a connection's messages of one chunk,
read as columns) or one by one (decoded per message); each sample carries its
position in the file (``order``, and ``sub`` for the n-th transform of a TF
message), so the arrays come out in file order whichever way they came in.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

Key = tuple[int, int]


@dataclass
class Rows:
    """Columns of samples, added in blocks or one at a time.

    Args:
        names: The columns; each sample has one value (a number or a vector) per column.
    """

    names: tuple[str, ...]
    _blocks: list[tuple[np.ndarray, np.ndarray, tuple[np.ndarray, ...]]] = field(
        default_factory=list
    )
    _single: list[tuple[int, int, tuple[Any, ...]]] = field(default_factory=list)
    first: Key | None = None

    def __len__(self) -> int:
        return sum(len(b[0]) for b in self._blocks) + len(self._single)

    def _saw(self, key: Key) -> None:
        if self.first is None or key < self.first:
            self.first = key

    def extend(self, order: np.ndarray, sub: np.ndarray | int, *columns: np.ndarray) -> None:
        """Add a block of samples: one array per column, with a row per sample."""
        if not len(order):
            return
        subs = np.broadcast_to(np.asarray(sub, dtype=np.int64), order.shape)
        at = int(np.lexsort((subs, order))[0])
        self._saw((int(order[at]), int(subs[at])))
        self._blocks.append((np.asarray(order, dtype=np.int64), subs, columns))

    def append(self, order: int, sub: int, *values: Any) -> None:
        """Add one sample."""
        self._saw((order, sub))
        self._single.append((order, sub, values))

    def arrays(self) -> list[np.ndarray]:
        """One array per column, every sample in file order."""
        blocks = list(self._blocks)
        if self._single:
            order = np.array([s[0] for s in self._single], dtype=np.int64)
            sub = np.array([s[1] for s in self._single], dtype=np.int64)
            columns = tuple(
                np.asarray([s[2][i] for s in self._single], dtype=np.float64)
                for i in range(len(self.names))
            )
            blocks.append((order, sub, columns))
        if not blocks:
            return [np.zeros(0) for _ in self.names]
        order = np.concatenate([b[0] for b in blocks])
        sub = np.concatenate([b[1] for b in blocks])
        sequence = np.lexsort((sub, order))
        return [
            np.concatenate([np.asarray(b[2][i], dtype=np.float64) for b in blocks])[sequence]
            for i in range(len(self.names))
        ]
