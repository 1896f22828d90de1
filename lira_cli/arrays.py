"""Array helpers that every room may use (they import nothing of lira's)."""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

#: Boolean and integer index arrays.
BoolArray = npt.NDArray[np.bool_]
IntArray = npt.NDArray[np.int64]


def distinct(values: npt.ArrayLike) -> npt.NDArray[Any]:
    """The sorted distinct values of ``values``, as ``np.unique(values)`` gives them.

    numpy 2's plain ``np.unique`` asks ``np.ma.is_masked`` of its input, and the first
    such call in a process imports ``numpy.ma`` (50 ms, on the critical path of reading a
    recording in a fresh worker); asked for the counts too, it never does.
    """
    return np.asarray(np.unique(values, return_counts=True)[0])


__all__ = ["BoolArray", "IntArray", "distinct"]
