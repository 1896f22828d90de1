"""Measuring how a task is taught, headless: random scenes, a truthful teacher, statistics.

``scenes`` makes new scenes from the demonstrations' frame poses; ``teacher``
answers like a teacher who knows the intended frame; ``simulate`` runs the
queries scene after scene (knowledge grows) and sums up, for ``lira simulate``.
"""

from .scenes import random_scenes
from .simulate import ModeReport, Report, default_intended, simulate
from .teacher import TruthfulTeacher

__all__ = [
    "ModeReport",
    "Report",
    "TruthfulTeacher",
    "default_intended",
    "random_scenes",
    "simulate",
]
