"""What each feedback mode offers, and what it does with the other kinds of answer.

A mode offers yes, its own correction and skip; every other kind is accepted
too, with its own meaning (README, "Answers"). Checked through the session,
the JSON-lines protocol and the text prompt.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from lira_cli.model import Answer, Feedback
from lira_cli.model.answers import ANSWERS
from lira_cli.query import Ask, Invalid, Resolved, Session
from tests.query import teacher
from tests.support import SAMPLES, Lira, copy_task, query_jsonl, triple

BROKEN = SAMPLES / "boxes" / "scenes" / "stack_broken.json"
CORRECTIONS = {"label": "no", "push": "push", "move": "move"}


def _other_answer(kind: str, session: Session) -> Answer:
    """An answer of ``kind`` that says the proposed box_orange is wrong and box_green is right."""
    green = teacher.true_goal(session, ["box_green"])
    assert session.pending is not None
    if kind == "push":
        return Answer(
            kind="push", direction=triple(green - np.array(session.pending.goal.position))
        )
    if kind == "move":
        return Answer(kind="move", position=triple(green))
    return Answer(kind="no")


def _pending(session: Session) -> Ask | None:
    return session.pending


@pytest.mark.parametrize("mode", ["label", "push", "move"])
def test_each_mode_offers_yes_its_correction_and_skip(mode: Feedback) -> None:
    assert ANSWERS.offered(mode) == ("yes", CORRECTIONS[mode], "skip")
    assert ANSWERS.correction(mode) == CORRECTIONS[mode]


@pytest.mark.parametrize("mode", ["label", "push", "move"])
def test_the_session_accepts_every_other_kind_in_each_mode_with_its_own_meaning(
    learned: dict[str, Path], mode: Feedback
) -> None:
    for kind in ("no", "push", "move"):
        if kind == CORRECTIONS[mode]:
            continue
        s = teacher.broken_stack(learned, mode)
        assert s.pending is not None
        assert s.pending.feedback == mode

        events = s.answer(_other_answer(kind, s))

        assert not any(isinstance(e, Invalid) for e in events), (mode, kind)
        entry = s.model.history[-1]
        assert (entry.feedback, entry.answer.kind) == (mode, kind)
        assert "box_orange" in [c for f in entry.eliminated for c in f]
        # Whatever the kind, the query ends on the box the answer pointed at.
        while _pending(s) is not None:
            s.answer(Answer(kind="yes"))
        assert s.plan[1].frames == [["box_green"]]


@pytest.mark.parametrize("mode", ["label", "push", "move"])
def test_the_protocol_takes_an_answer_of_another_mode(
    lira: Lira, learned: dict[str, Path], tmp_path: Path, mode: Feedback
) -> None:
    task = copy_task(learned["boxes"], tmp_path)
    other = "push" if mode != "push" else "no"
    answer = (
        {"answer": "push", "direction": [0.0, 1.0, 0.0]} if other == "push" else {"answer": "no"}
    )

    result, events = query_jsonl(
        lira,
        [task, "--scene", BROKEN, "--feedback", mode, "--dry-run"],
        [answer, {"answer": "yes"}],
    )

    assert result.exit_code == 0, result.stderr
    asks = [e for e in events if e["event"] == "ask"]
    assert asks
    assert all(a["feedback"] == mode for a in asks)
    assert "invalid" not in [e["event"] for e in events]
    assert events[-1]["event"] == "done"


@pytest.mark.parametrize("mode", ["label", "push", "move"])
def test_the_prompt_lists_every_answer_and_takes_one_of_another_mode(
    lira: Lira, learned: dict[str, Path], tmp_path: Path, mode: Feedback
) -> None:
    task = copy_task(learned["boxes"], tmp_path)
    typed = "n" if mode != "label" else "push +y"

    result = lira(
        "query", task, "--scene", BROKEN, "--feedback", mode, "--no-map", "--dry-run",
        stdin=f"help\n{typed}\ny\n",
    )  # fmt: skip

    assert result.exit_code == 0, result.stderr
    assert f"answer [{ANSWERS.prompt_choices()}]" in result.stdout
    assert "answer [y/n/push/move/skip/quit/help]" in result.stdout
    for word in ANSWERS.words:
        assert word.usage in result.stdout  # the help lists each answer
    assert "segment 2: resolved after asking" in result.stdout
    assert "stop; what was resolved is written" in result.stdout


def test_ask_events_name_the_mode_they_were_asked_in(learned: dict[str, Path]) -> None:
    modes: tuple[Feedback, ...] = ("label", "push", "move")
    for mode in modes:
        s = teacher.broken_stack(learned, mode)
        assert isinstance(s.pending, Ask)
        assert s.pending.feedback == mode
        events = s.answer(Answer(kind="skip"))
        assert isinstance(events[0], Resolved)
        assert events[0].group is None
