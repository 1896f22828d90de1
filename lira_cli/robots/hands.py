"""The simulated robot's teacher: a person who pushes or moves the compliant arm.

:class:`ScriptedTeacher` knows where each carried object should go (on top of
another one) and, when the robot heads for another place, corrects it the way
the paper's teacher does: a push towards the right place once the arm holds
the wrong goal, or a move of the arm to the right place, held until the robot
is sent there. It never answers in words; lira has to feel it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal, Protocol

import numpy as np

from ..geometry.transforms import FloatArray, path_deviation

Hands = Literal["push", "move", "none"]

#: How far (m) the teacher pushes the arm, and for how long (s).
PUSH_DEPTH = 0.03
PUSH_TIME = 0.8
#: How fast (m/s) the teacher moves the arm, speeding up and slowing down at MOVE_ACCEL
#: (m/s^2), as a hand does.
MOVE_SPEED = 0.2
MOVE_ACCEL = 0.5
#: A goal this close (m) to the teacher's is right.
RIGHT = 0.01
#: The teacher waits this long (s) after the arm holds a wrong goal.
REACTION = 0.3
#: Having moved the arm to the place meant, the hand holds it there (within half of
#: :data:`RIGHT`) this long (s) before it lets go: on a compliant arm the equilibrium lira
#: sends follows the arm, so a hand that let go at once would leave it where the
#: equilibrium lagged, short of the place.
HOLD = 1.5
#: A hand that leans on the arm keeps this far (m) ahead of it at most.
LEAD = 0.01
#: Moving the arm farther than this (m) across, the hand lifts it this much above the higher
#: of where it is and where it goes, carries it over and sets it down, as a person lifts a box
#: over what stands between (the stand of a place, a stack).
LIFT = 0.05
#: ... and at least this far (m) over the top of every other object near its way, the box it
#: carries included: a stack of two between takes a box carried 5 cm over the place off it.
CLEAR = 0.02
#: The most force (N) a leaning hand that leans harder (``ScriptedTeacher.harder``) comes to.
HARDEST = 20.0


@dataclass
class Touch:
    """What the teacher's hand does to the arm now: an offset from where the controller
    holds it, or the position where the hand holds it (overriding the controller)."""

    offset: FloatArray = field(default_factory=lambda: np.zeros(3))
    held_at: FloatArray | None = None
    #: The most force (N) the hand holding the arm exerts (None: as much as it takes).
    most: float | None = None


@dataclass
class ScriptedTeacher:
    """A teacher who means ``intended[carried] = target``: put the carried object on the target.

    Args:
        intended: Carried object to the object it goes on.
        hands: ``push`` or ``move`` (``none``: never touches the arm).
        heights: Object heights (m), default 5 cm (a box of the samples).
        spots: Carried object to the end-effector position (base frame) where it goes
            instead: a place on the table rather than on an object.
        say: Where the hand says what it does, as it does it (a line each: a push, a
            move, letting go), for a person watching.
        right: A goal this close (m) to the teacher's place is right (:data:`RIGHT`); a
            task learned from a kinesthetic demonstration places a box where the teacher's
            own hand put it then, a few millimetres off centre.
        lean: Moving the arm, the hand leans on it with this much force (N) at most and
            moves on only as far as the arm gives (:data:`LEAD` ahead of it), as a person
            guiding a compliant arm does; None: it drags the arm at its own pace
            (:data:`MOVE_SPEED`), as hard as that takes.
        lift: Moving the arm to a place farther than this across, the hand lifts it this
            much over (:data:`LIFT`; 0: straight there).
        harder: A leaning hand the arm does not give to (a box it holds pressed on another
            takes the hand's first newtons) leans this much harder (N/s) for as long as it
            does not give, up to :data:`HARDEST`, and eases off at that rate while it gives,
            as a person does; 0: never more than ``lean``.
    """

    intended: dict[str, str]
    hands: Hands = "push"
    heights: dict[str, float] = field(default_factory=dict)
    spots: dict[str, FloatArray] = field(default_factory=dict)
    say: Callable[[str], None] | None = None
    right: float = RIGHT
    lean: float | None = None
    lift: float = LIFT
    harder: float = 0.0
    #: The robot's control period (s), set by the robot.
    dt: float = 0.01
    #: When (the robot's clock) each push began and the hand let go.
    pushes: list[tuple[float, float]] = field(default_factory=list)
    _pushed: list[FloatArray] = field(default_factory=list)
    _push_start: float | None = None
    _push_dir: FloatArray = field(default_factory=lambda: np.zeros(3))
    _wrong_since: float | None = None
    _held: FloatArray | None = None
    _there_since: float | None = None
    _speed: float = 0.0
    #: How long (s) the leaning hand has waited for the arm to give, this time.
    _waited: float = 0.0
    #: Where the moving hand goes on its way to the place it means (up, over).
    _via: list[FloatArray] = field(default_factory=list)
    #: The tops of the objects not carried, and how far the carried one reaches below the
    #: end-effector (m), as last seen; its height (m), taken as its width too (a cube).
    _tops: FloatArray = field(default_factory=lambda: np.zeros((0, 3)))
    _reach: float = 0.0
    _size: float = 0.05

    def meant(
        self, carried: str, objects: dict[str, FloatArray], ee_in_object: FloatArray
    ) -> FloatArray | None:
        """Where the end-effector should release ``carried``: on top of its target."""
        others = [o[:3, 3] for name, o in objects.items() if name != carried]
        self._tops = np.array(others, dtype=np.float64).reshape(-1, 3)
        self._size = self.heights.get(carried, 0.05)
        self._reach = self._size + float(ee_in_object[2])
        if carried in self.spots:
            return np.asarray(self.spots[carried], dtype=np.float64)
        target = self.intended.get(carried)
        if target is None or target not in objects:
            return None
        top = objects[target][:3, 3] + np.array([0.0, 0.0, self.heights.get(carried, 0.05)])
        return np.asarray(top + ee_in_object, dtype=np.float64)

    def touch(  # noqa: PLR0911 - one return per state of the hand
        self,
        t: float,
        goal: FloatArray | None,
        ee: FloatArray,
        at_rest: bool,
        meant: FloatArray | None,
    ) -> Touch:
        """The hand at time ``t``: ``goal`` commanded, ``ee`` where the arm is, ``meant`` the right place."""
        if self.hands == "none" or meant is None or goal is None:
            self._held = None
            return Touch()
        # Holding the arm, the hand lets go only once it has held it at the place it means:
        # on the way, the equilibrium lira sends to make the arm compliant (where the arm is)
        # passes near that place too.
        there = self._held is not None and bool(np.linalg.norm(ee - meant) < self.right / 2)
        self._there_since, settled = _held_there(self._there_since, there, t)
        if settled:
            # Held there long enough, whatever lira commands now: if it then holds the arm
            # at a place not meant, the teacher sees that afresh, as at any other goal.
            self._say(f"held the arm at {_at(ee)}, the place I mean, for {HOLD:g} s: letting go")
            self._held, self._there_since, self._wrong_since = None, None, None
            return Touch()
        if np.linalg.norm(goal - meant) < self.right and self._held is None:
            if self._push_start is not None:
                self.pushes.append((self._push_start, t))
                self._push_start = None
                self._say("let go (lira sent the arm to the place I mean)")
            self._wrong_since = None
            return Touch()
        if self._held is not None:
            return self._move(ee, meant)
        if self._push_start is not None:
            return self._push(t)
        if not at_rest:
            self._wrong_since = None
            return Touch()
        self._wrong_since = t if self._wrong_since is None else self._wrong_since
        if t - self._wrong_since < REACTION:
            return Touch()
        if self.hands == "move":
            self._held, self._speed, self._via = ee.copy(), 0.0, self._over(ee, meant)
            self._say(f"the arm holds {_at(goal)}, not the place I mean: moving it to {_at(meant)}")
            return self._move(ee, meant)
        if any(np.linalg.norm(goal - g) < 1e-4 for g in self._pushed):
            return Touch()  # pushed at this goal already: wait for lira to propose another
        self._pushed.append(goal.copy())
        direction = meant - goal
        self._push_dir = direction / max(float(np.linalg.norm(direction)), 1e-9)
        self._push_start = t
        self._say(
            f"the arm holds {_at(goal)}, not the place I mean ({_at(meant)}): "
            f"pushing it {100 * PUSH_DEPTH:.0f} cm that way for {PUSH_TIME:g} s"
        )
        return self._push(t)

    def _over(self, here: FloatArray, meant: FloatArray) -> list[FloatArray]:
        """The moving hand's way to ``meant`` before it sets the arm down there: up and over
        by ``lift`` (and by :data:`CLEAR` over the objects near the way, what it carries
        hanging below the hand), or nothing when the place is less than ``lift`` across (or
        ``lift`` is 0)."""
        if self.lift <= 0 or float(np.linalg.norm((meant - here)[:2])) < self.lift:
            return []
        top = max(float(here[2]), float(meant[2])) + self.lift
        # Near enough to be touched: half of either cube's width apart, and the clearance.
        off_way = path_deviation(self._tops[:, :2], here[:2], meant[:2])
        near = np.linalg.norm(off_way, axis=1) < self._size + CLEAR
        if near.any():
            top = max(top, float(self._tops[near, 2].max()) + CLEAR + self._reach)
        return [np.array([here[0], here[1], top]), np.array([meant[0], meant[1], top])]

    def _say(self, text: str) -> None:
        if self.say is not None:
            self.say(f"hand: {text}")

    def _push(self, t: float) -> Touch:
        assert self._push_start is not None
        elapsed = t - self._push_start
        if elapsed > PUSH_TIME:
            self.pushes.append((self._push_start, t))
            self._push_start = None
            self._wrong_since = None
            self._say("let go")
            return Touch()
        depth = PUSH_DEPTH * min(1.0, elapsed / 0.15)  # pressed in within 0.15 s
        return Touch(offset=depth * self._push_dir)

    def _move(self, ee: FloatArray, meant: FloatArray) -> Touch:
        assert self._held is not None
        dt = self.dt
        if self._via and np.linalg.norm(self._via[0] - self._held) < 1e-6:
            self._via.pop(0)
        step = (self._via[0] if self._via else meant) - self._held
        distance = float(np.linalg.norm(step))
        if self.lean is not None and np.linalg.norm(self._held - ee) >= LEAD:
            self._speed = 0.0  # the arm does not give: the hand waits, leaning on it
            # ... and leans harder, up to HARDEST (from which it eases off at once).
            longest = max(HARDEST - self.lean, 0.0) / self.harder if self.harder > 0 else 0.0
            self._waited = min(self._waited + dt, longest)
        else:
            # The arm gives: the hand eases off as slowly as it leaned in, so that an arm
            # that gives a millimetre and stops again is leaned on harder still.
            self._waited = max(0.0, self._waited - dt)
            self._speed = min(
                MOVE_SPEED, self._speed + MOVE_ACCEL * dt, np.sqrt(2 * MOVE_ACCEL * distance)
            )
            if distance > 1e-9:
                self._held = self._held + step * min(1.0, max(self._speed, 1e-3) * dt / distance)
        lean = None if self.lean is None else self.lean + self.harder * self._waited
        return Touch(held_at=self._held.copy(), most=lean)


def _held_there(since: float | None, there: bool, t: float) -> tuple[float | None, bool]:
    """Since when the hand has held the arm at its place (None: it is not there now), and
    whether it has held it there for :data:`HOLD`."""
    since = (t if since is None else since) if there else None
    return since, since is not None and t - since >= HOLD


def _at(position: FloatArray) -> str:
    return " ".join(f"{round(float(v), 3) + 0.0:.3f}" for v in position)


class Hand(Protocol):
    """What the simulated robot asks of a teacher, every control period."""

    dt: float

    def meant(
        self, carried: str, objects: dict[str, FloatArray], ee_in_object: FloatArray
    ) -> FloatArray | None:
        """Where the end-effector should release ``carried``, if the teacher knows."""

    def touch(
        self,
        t: float,
        goal: FloatArray | None,
        ee: FloatArray,
        at_rest: bool,
        meant: FloatArray | None,
    ) -> Touch:
        """The hand on the arm now."""


#: Directions a person types: ``push +x`` and so on.
AXES = {
    f"{sign}{axis}": (1.0 if sign == "+" else -1.0) * np.eye(3)[i]
    for i, axis in enumerate("xyz")
    for sign in "+-"
}


@dataclass
class KeyboardTeacher:
    """A person at the simulated robot's keyboard (``--hands keyboard``).

    ``push +x`` (``-x``, ``+y``, ... or ``push DX DY DZ``) pushes the arm 3 cm that
    way for 0.8 s; ``move X Y Z`` (base frame, m) takes the arm there and holds it,
    once there, for at least 1.5 s and until lira sends it a goal within 1 cm (or
    ``let go``).
    """

    dt: float = 0.01
    _push: FloatArray | None = None
    _push_start: float | None = None
    _target: FloatArray | None = None
    _held: FloatArray | None = None
    _there_since: float | None = None

    def command(self, line: str) -> str:
        """Take one typed line; what the teacher does, or how to type it."""
        words = line.split()
        try:
            if words[:1] == ["push"] and len(words) in (2, 4):
                d = AXES[words[1]] if len(words) == 2 else np.array([float(w) for w in words[1:]])
                self._push = d / max(float(np.linalg.norm(d)), 1e-9)
                return (
                    f"pushing towards {' '.join(f'{round(v, 2) + 0.0:+.2f}' for v in self._push)}"
                )
            if words[:1] == ["move"] and len(words) == 4:
                self._target = np.array([float(w) for w in words[1:]])
                return "moving the arm there; it stays there until lira sends it a goal within 1 cm"
        except (KeyError, ValueError):
            pass
        if words == ["let", "go"]:
            self._target = None
            return "let go"
        return "type push +x|-x|+y|-y|+z|-z, push DX DY DZ, move X Y Z (m, base frame) or let go"

    def meant(
        self, carried: str, objects: dict[str, FloatArray], ee_in_object: FloatArray
    ) -> FloatArray | None:
        """A person says where by moving the arm, not in advance."""
        return None

    def touch(
        self,
        t: float,
        goal: FloatArray | None,
        ee: FloatArray,
        at_rest: bool,
        meant: FloatArray | None,
    ) -> Touch:
        """The hand as typed: a push under way, or the arm held at the place moved to."""
        if self._push is not None and self._push_start is None:
            self._push_start = t
        if self._push_start is not None:
            elapsed = t - self._push_start
            if elapsed <= PUSH_TIME and self._push is not None:
                return Touch(offset=PUSH_DEPTH * min(1.0, elapsed / 0.15) * self._push)
            self._push, self._push_start = None, None
        target = self._target
        # As the scripted hand: let go once the arm has been held at the target for HOLD
        # (lira's compliance equilibrium follows the arm, so it is near the target too).
        there = target is not None and bool(np.linalg.norm(ee - target) < RIGHT / 2)
        self._there_since, settled = _held_there(self._there_since, there, t)
        if target is None or (
            goal is not None and np.linalg.norm(goal - target) < RIGHT and settled
        ):
            self._target, self._held, self._there_since = None, None, None
            return Touch()
        held = ee.copy() if self._held is None else self._held
        step = target - held
        distance = float(np.linalg.norm(step))
        if distance > 1e-9:
            held = held + step * min(1.0, MOVE_SPEED * self.dt / distance)
        self._held = held
        return Touch(held_at=held.copy())


__all__ = ["Hand", "Hands", "KeyboardTeacher", "ScriptedTeacher", "Touch"]
