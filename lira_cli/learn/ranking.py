"""Ranking by inter-demonstration variance (C.1), with a test scaled to the observed noise.

Each candidate's variance is the trace of the sample covariance of its
relative goals over ``n`` demonstrations: for a candidate that is right, it
measures only how precisely the teacher placed the goal, and it has about
``3 (n - 1)`` degrees of freedom. Under the hypothesis that a candidate is
as right as the best one, the ratio of its variance to the lowest follows an
F distribution with ``(3 (n - 1), 3 (n - 1))`` degrees of freedom. So:

- a candidate is kept when its variance is at most :func:`keep_ratio` (the
  99th percentile of that distribution) times the lowest, or at most
  ``variance_tolerance`` (m²) above it: differences below the tolerance mean
  nothing, however noise-free the best candidate was;
- a candidate eliminated by this test is *doubtful* when its variance is
  within :func:`doubt_ratio` (the 99.99th percentile) of the lowest, or below
  :data:`SPREAD_FRACTION` of the end-effector's own spread (the base frame's
  variance): the demonstrations prefer the kept candidates, but not by
  enough to never ask. In a new scene where a doubtful candidate's goal
  parts from the kept ones, the query asks to confirm before executing
  ("the demonstrations prefer X; confirm").

With two demonstrations the ratios are 29.5 and 659; with three, 8.5 and 45.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache
from itertools import repeat

import numpy as np
import numpy.typing as npt

from ..geometry.transforms import FloatArray
from .candidates import Draft

IntArray = npt.NDArray[np.int64]

#: Below this, a candidate's variance is as low as the best one's (p of the F test).
KEEP_LEVEL = 0.01
#: Below this, an eliminated candidate is certainly worse; above it, it is doubtful.
DOUBT_LEVEL = 1e-4
#: An eliminated candidate explaining at least half the end-effector's spread is doubtful.
SPREAD_FRACTION = 0.5


@lru_cache(maxsize=64)
def _ratio(n_demos: int, level: float) -> float:
    from scipy.special import fdtri  # noqa: PLC0415 - only ranking needs it

    dof = 3 * max(n_demos - 1, 1)
    # The (1 - level) quantile of the F distribution with (dof, dof) degrees of freedom.
    return float(fdtri(dof, dof, 1.0 - level))


def keep_ratio(n_demos: int) -> float:
    """Variance ratio to the lowest up to which a candidate is kept."""
    return _ratio(n_demos, KEEP_LEVEL)


def doubt_ratio(n_demos: int) -> float:
    """Variance ratio to the lowest up to which an eliminated candidate is doubtful."""
    return _ratio(n_demos, DOUBT_LEVEL)


def rank_by_variance(row: list[Draft], tolerance: float, n_demos: int) -> None:
    """Eliminate the candidates of one segment whose variance is clearly above the lowest.

    Candidates already eliminated (by a prior or the teacher) neither take
    part nor set the lowest variance.
    """
    variances = [d.variance for d in row if d.reason is None and d.variance is not None]
    if not variances:
        return
    bar = max(min(variances) * keep_ratio(n_demos), min(variances) + tolerance)
    for draft in row:
        if draft.reason is None and draft.variance is not None and draft.variance > bar:
            draft.reason = "variance"


#: A candidate's reason as a code, to read thousands at once: valid (no reason),
#: eliminated by the variance test, eliminated otherwise.
VALID, BY_VARIANCE, OTHERWISE = 0, 1, 2
_CODES: dict[str | None, int] = {None: VALID, "variance": BY_VARIANCE}


def reason_codes(reasons: Sequence[str | None]) -> npt.NDArray[np.int8]:
    """``(n,)`` the code of each reason (:data:`VALID`, :data:`BY_VARIANCE`, :data:`OTHERWISE`)."""
    return np.fromiter(
        map(_CODES.get, reasons, repeat(OTHERWISE)), dtype=np.int8, count=len(reasons)
    )


def doubtful(
    codes: npt.NDArray[np.int8], variances: FloatArray, spread: float | None, n_demos: int
) -> IntArray:
    """Rows of candidates the variance test eliminated, but not beyond doubt.

    The lowest variance is taken over the candidates the test compared (valid
    or eliminated by variance), as when learning; the end-effector's spread is
    the variance of the base frame's candidate.

    Args:
        codes: ``(n,)`` each candidate's :func:`reason_codes`.
        variances: ``(n,)`` their variances, NaN where they have none (one demonstration).
        spread: The base frame candidate's variance, if it has one.
        n_demos: Demonstrations the variances are over.
    """
    by_variance = codes == BY_VARIANCE
    known = variances[(codes <= BY_VARIANCE) & ~np.isnan(variances)]
    if known.size == 0 or n_demos < 2:
        return np.zeros(0, dtype=np.int64)
    bar = max(float(known.min()) * doubt_ratio(n_demos), SPREAD_FRACTION * (spread or 0.0))
    with np.errstate(invalid="ignore"):
        return np.flatnonzero(by_variance & (variances <= bar)).astype(np.int64)
