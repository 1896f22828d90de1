"""The thresholds of learning, as the core knows them (the CLI gives them as flags)."""

from __future__ import annotations

from dataclasses import dataclass

#: Default width change as a fraction of the observed width range (automatic detection).
CHANGE_FRACTION = 0.15


@dataclass(frozen=True)
class Settings:
    """Thresholds of learning (the flags of ``lira learn``)."""

    closed_below: float | None = None
    open_above: float | None = None
    min_dwell: float = 0.1
    min_displacement: float = 0.01
    manipulation_distance: float = 0.02
    variance_tolerance: float = 0.001
    max_gap: float = 0.5
    pairs: bool = False
