"""Regrouping after an answer reuses the groups that stay: the same groups as grouping anew."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pytest

from lira_cli.model import Answer
from lira_cli.query import group_goals
from lira_cli.query.groups import Grouped
from lira_cli.query.placing import Placed
from tests.query.teacher import sample_session, standing


def _partition(labels: np.ndarray, rows: np.ndarray) -> set[frozenset[int]]:
    """The groups as sets of row numbers (``rows`` maps local rows to the original ones)."""
    return {frozenset(rows[labels == k].tolist()) for k in np.unique(labels)}


@pytest.mark.parametrize("angle", [None, 0.5])
@pytest.mark.parametrize("seed", range(6))
def test_taking_whole_groups_away_leaves_every_other_group_as_it_was(
    seed: int, angle: float | None
) -> None:
    rng = np.random.default_rng(seed)
    # Clumps of goals, as pairs of frames give: many goals within a group radius of each other.
    centres = rng.uniform(-0.2, 0.2, (40, 3))
    positions = centres[rng.integers(0, 40, 600)] + rng.normal(0.0, 0.015, (600, 3))
    quats = rng.normal(size=(600, 4))
    quats /= np.linalg.norm(quats, axis=1, keepdims=True)
    order = rng.permutation(600)
    labels = group_goals(positions, quats, 0.02, angle, order.tolist())
    gone = rng.choice(labels.max() + 1, size=(labels.max() + 1) // 3, replace=False)
    kept = np.flatnonzero(~np.isin(labels, gone))

    local = np.full(600, -1)
    local[kept] = np.arange(len(kept))
    fresh = group_goals(
        positions[kept], quats[kept], 0.02, angle, local[order[np.isin(order, kept)]].tolist()
    )

    assert _partition(fresh, kept) == _partition(labels[kept], kept)


def _asked(learned: Mapping[str, Path], name: str, scene: str) -> list[tuple[object, ...]]:
    """Every question of a query whose teacher says no to the first proposal of each segment
    (and to a rule), yes to the next: segment, goal, group, groups left."""
    session = sample_session(learned[name], name, scene, "label")
    asked: list[tuple[object, ...]] = []
    events = session.start()
    while (ask := standing(session)) is not None:
        again = any(a[0] == ask.segment for a in asked)
        asked.append((ask.segment, ask.goal, ask.group, ask.groups_left))
        no = session.pending_rule is not None or not again
        events = session.answer(Answer(kind="no" if no else "yes"))
    asked.append(tuple(type(e).__name__ for e in events))
    return asked


SCENES = [("boxes", "stack_broken"), ("cucumber_box", "other_box"), ("fruit", "crates_shuffled")]


def test_a_query_asks_the_same_whether_groups_are_reused_or_made_anew(
    learned: Mapping[str, Path], monkeypatch: pytest.MonkeyPatch
) -> None:
    reuses = []
    without = Grouped.without

    def counted(self: Grouped, taken: np.ndarray) -> Grouped | None:
        fewer = without(self, taken)
        reuses.append(fewer is not None)
        return fewer

    monkeypatch.setattr(Grouped, "without", counted)
    reused = [_asked(learned, name, scene) for name, scene in SCENES]
    assert any(reuses)
    # No grouping kept on the placement: every regrouping groups anew.
    monkeypatch.setattr(Placed, "grouped", property(lambda self: None, lambda self, value: None))
    anew = [_asked(learned, name, scene) for name, scene in SCENES]

    assert all(len(asked) > 1 for asked in reused)
    assert reused == anew
