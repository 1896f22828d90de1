"""Learning a task model from demonstrations: candidates, priors, variance ranking."""

from .pipeline import learn

__all__ = ["learn"]
