"""Learning a task model from demonstrations: candidates, priors, variance ranking.

``pipeline`` (pydantic, scipy) loads on first use: ``reading`` starts the
recordings' worker processes before it.
"""

from typing import TYPE_CHECKING

from ..lazy import lazy_attributes

if TYPE_CHECKING:
    from .pipeline import learn as learn

__getattr__ = lazy_attributes(__name__, ("pipeline",), {"learn"})

__all__ = ["learn"]
