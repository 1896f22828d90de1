"""A segment's candidates as columns, read out of the task model once per session.

What a candidate is never changes during a query (its frames, its relative
goal, its variance); only its status does, and a question changes it in the
model and in the table together (:meth:`CandidateTable.set_reason`). Reading
20,000 candidates out of the model takes longer than placing and grouping
them, so a session reads every segment's table when it is made, and each
question works on arrays alone.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt

from ..geometry.transforms import FloatArray
from ..learn.ranking import reason_codes
from ..model import Candidate, Reason, TaskModel, transforms_from_poses
from .priors import FrameColumns, IntArray


@dataclass(frozen=True)
class CandidateTable:
    """The unchanging part of candidates, one row each.

    Attributes:
        columns: Their frames.
        goals: ``(n, 4, 4)`` their relative goals (for a pair, x is a proportion of
            the distance between its two frames).
        variances: ``(n,)`` their variances, NaN where they have none (one demonstration).
        codes: ``(n,)`` their reasons for elimination, coded
            (:func:`~lira_cli.learn.ranking.reason_codes`): the one column that changes.
    """

    columns: FrameColumns
    goals: FloatArray
    variances: FloatArray
    codes: npt.NDArray[np.int8]

    @classmethod
    def of(cls, candidates: Sequence[Candidate] | CandidateTable) -> CandidateTable:
        """The table of ``candidates`` (a table is taken as it is)."""
        if isinstance(candidates, CandidateTable):
            return candidates
        variances = [c.variance for c in candidates]
        return cls(
            FrameColumns.of(candidates),
            transforms_from_poses([c.relative_goal for c in candidates]),
            np.array([np.nan if v is None else v for v in variances], dtype=np.float64),
            reason_codes([c.reason for c in candidates]),
        )

    def __len__(self) -> int:
        return len(self.variances)

    def take(self, rows: IntArray) -> CandidateTable:
        """The table of these rows (a copy: :meth:`set_reason` on it changes only it)."""
        return CandidateTable(
            self.columns.take(rows), self.goals[rows], self.variances[rows], self.codes[rows]
        )

    def set_reason(
        self, candidates: Sequence[Candidate], rows: Sequence[int], reason: Reason | None
    ) -> None:
        """Eliminate the candidates of ``rows`` for ``reason`` (None: make them valid
        again), in the model's ``candidates`` and in the table."""
        status: Literal["valid", "eliminated"] = "valid" if reason is None else "eliminated"
        for i in rows:
            candidate = candidates[i]
            candidate.status = status
            candidate.reason = reason
        self.codes[np.asarray(rows, dtype=np.int64)] = reason_codes([reason])[0]

    def spread(self, base: str) -> float | None:
        """The variance of the base frame's own candidate (the end-effector's spread), if any."""
        on_base = self.columns.find([base])
        if len(on_base) == 0 or np.isnan(self.variances[on_base[0]]):
            return None
        return float(self.variances[on_base[0]])


def working_copy(model: TaskModel) -> TaskModel:
    """A copy the session may change: its candidates, history and progress (the
    demonstrations, which it only reads, are shared)."""
    segments = [
        segment.model_copy(update={"candidates": [c.model_copy() for c in segment.candidates]})
        for segment in model.segments
    ]
    return model.model_copy(
        update={
            "segments": segments,
            "history": list(model.history),
            "progress": list(model.progress),
        }
    )
