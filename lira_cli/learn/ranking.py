"""Ranking by inter-demonstration variance (C.1)."""

from __future__ import annotations

from .candidates import Draft


def rank_by_variance(row: list[Draft], tolerance: float) -> None:
    """Eliminate the candidates of one segment more than ``tolerance`` (m²) above its lowest variance.

    Candidates already eliminated (by a prior or the teacher) neither take
    part nor set the lowest variance.
    """
    variances = [d.variance for d in row if d.reason is None and d.variance is not None]
    if not variances:
        return
    lowest = min(variances)
    for draft in row:
        if (
            draft.reason is None
            and draft.variance is not None
            and draft.variance > lowest + tolerance
        ):
            draft.reason = "variance"
