"""The simulated teacher's hand does what a person's does: the tests rely on it."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from lira_cli.robots.hands import HARDEST, HOLD, LEAD, REACTION, ScriptedTeacher

DT = 0.01
WRONG = np.array([0.5, 0.0, 0.1])
MEANT = np.array([0.5, 0.2, 0.1])


def _holding(teacher: ScriptedTeacher, ee: np.ndarray) -> float:
    """The teacher sees the arm at rest on the wrong goal and takes hold: the time then."""
    t = 0.0
    while t <= REACTION + DT:
        touch = teacher.touch(t, WRONG, ee, True, MEANT)
        t += DT
    assert touch.held_at is not None
    return t


def test_a_leaning_hand_the_arm_does_not_give_to_leans_harder_until_it_gives() -> None:
    teacher = ScriptedTeacher({}, "move", dt=DT, lean=4.0, harder=4.0, lift=0.0)
    t = _holding(teacher, WRONG)
    most: list[float] = []
    for _ in range(800):  # 8 s, the arm held where it is (a box pressed on another)
        touch = teacher.touch(t, WRONG, WRONG, True, MEANT)
        assert touch.most is not None
        most.append(touch.most)
        t += DT
    assert touch.held_at is not None
    assert np.linalg.norm(touch.held_at - WRONG) == pytest.approx(LEAD, abs=0.002)
    assert most[0] == pytest.approx(4.0, abs=0.1)
    # Once LEAD ahead of the arm, the hand waits, leaning 4 N/s harder.
    assert most[300] - most[200] == pytest.approx(4.0, abs=0.05)
    assert most[-1] == HARDEST
    # The arm gives (it follows the hand): the hand eases off, as slowly as it leaned in.
    eased: list[float] = []
    at: np.ndarray | None = touch.held_at
    while at is not None:
        touch = teacher.touch(t, WRONG, at.copy(), False, MEANT)
        eased += [] if touch.most is None else [touch.most]
        at, t = touch.held_at, t + DT
    assert eased[100] == pytest.approx(HARDEST - 4.0, abs=0.1)
    assert all(a >= b for a, b in itertools.pairwise(eased))
    # Not told to lean harder, it never does.
    steady = ScriptedTeacher({}, "move", dt=DT, lean=4.0, lift=0.0)
    t = _holding(steady, WRONG)
    for _ in range(300):
        assert steady.touch(t, WRONG, WRONG, True, MEANT).most == 4.0
        t += DT


def test_a_hand_that_held_the_arm_at_its_place_lets_go_whatever_lira_commands_then() -> None:
    teacher = ScriptedTeacher({}, "move", dt=DT, lift=0.0)
    t = _holding(teacher, WRONG)
    # The arm at the place meant, lira's goal (the equilibrium following the arm, or the
    # next goal) elsewhere: held for HOLD, not before, and then let go.
    elsewhere = MEANT + np.array([0.0, 0.0, 0.1])
    held = []
    while t < 3 * HOLD:
        held.append(teacher.touch(t, elsewhere, MEANT, False, MEANT).held_at is not None)
        t += DT
    let_go = held.index(False)
    assert let_go * DT == pytest.approx(HOLD, abs=2 * DT)
    assert not any(held[let_go:])  # the arm not at rest: no new move


def _highest_on_the_way(teacher: ScriptedTeacher) -> float:
    """The arm follows the moving hand from WRONG to MEANT: the highest it takes the arm (m)."""
    t, highest = _holding(teacher, WRONG), 0.0
    at = WRONG.copy()
    for _ in range(2000):
        touch = teacher.touch(t, WRONG, at, False, MEANT)
        if touch.held_at is None:
            break
        at, t = touch.held_at.copy(), t + DT
        highest = max(highest, float(at[2]))
    return highest


def test_a_hand_carrying_a_box_lifts_it_over_a_stack_on_its_way_as_a_person_does() -> None:
    # Box 5 held with the hand 17 mm below its top, carried from WRONG to MEANT; a stack of
    # two (its top at 0.15 m) stands halfway, and one to the side, out of the way.
    box_5 = np.eye(4)
    box_5[:3, 3] = WRONG + np.array([0.0, 0.0, 0.017])
    stack, aside = np.eye(4), np.eye(4)
    stack[:3, 3], aside[:3, 3] = [0.5, 0.1, 0.15], [0.8, 0.1, 0.30]
    ee_in_box = np.array([0.0, 0.0, -0.017])
    teacher = ScriptedTeacher({}, "move", dt=DT, spots={"box_5": MEANT})
    assert (
        teacher.meant("box_5", {"box_5": box_5, "stack": stack, "far": aside}, ee_in_box)
        is not None
    )
    highest = _highest_on_the_way(teacher)
    # The box's bottom (5 cm under its top) clears the stack's top by 2 cm.
    assert highest + 0.017 - 0.05 == pytest.approx(0.15 + 0.02, abs=0.002)
    # With nothing on its way, the hand lifts it 5 cm over the higher end, as before.
    clear = ScriptedTeacher({}, "move", dt=DT, spots={"box_5": MEANT})
    clear.meant("box_5", {"box_5": box_5, "far": aside}, ee_in_box)
    assert _highest_on_the_way(clear) == pytest.approx(0.1 + 0.05, abs=0.002)
