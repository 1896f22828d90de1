"""The front ends of a query session: a text prompt, a JSON-lines protocol, and a live view.

Both only translate: events of :class:`~lira_cli.query.Session` out, answers
in. Neither decides anything about the task.
"""

from __future__ import annotations

import json
import math
import sys
import time
from collections.abc import Callable, Iterator
from typing import TYPE_CHECKING, Any, Protocol, TextIO

from rich.console import Console

from ..errors import LiraError
from ..geometry.transforms import FloatArray
from ..model import Answer, Pose
from ..query import Ask, Done, Event, Invalid, Resolved, Session
from ..query.answers import answer_lines, parse_answer_line
from .output import note_line, warning_line
from .querying import Outcome, text_summary
from .render import candidate_name

if TYPE_CHECKING:
    from ..view.foxglove import LiveView


class Quit:
    """The teacher asked to stop (or the input ended)."""


QUIT = Quit()
Parsed = Answer | Quit | str  # an answer, the request to stop, or a hint about what was wrong

_AXES = {
    "+x": (1.0, 0.0, 0.0),
    "-x": (-1.0, 0.0, 0.0),
    "+y": (0.0, 1.0, 0.0),
    "-y": (0.0, -1.0, 0.0),
    "+z": (0.0, 0.0, 1.0),
    "-z": (0.0, 0.0, -1.0),
}

TEXT_HELP = """answers:
  y, yes            the proposed goal is right
  n, no             it is wrong: propose another
  push DX DY DZ     it is wrong, the right goal lies that way (base frame); or push +x, -x, +y, -y, +z, -z
  move X Y Z        the right goal is there (base frame, metres)
  skip              leave this segment unresolved (nothing is learned from it)
  quit              stop; nothing is written
  help              this list"""


def _vector(words: list[str], what: str) -> tuple[float, float, float] | str:
    if len(words) != 3:
        return f"{what} needs three numbers X Y Z"
    try:
        values = tuple(float(w) for w in words)
    except ValueError:
        return f"{what} needs three numbers X Y Z, got {' '.join(words)!r}"
    if not all(math.isfinite(v) for v in values):
        return f"{what} needs finite numbers, got {' '.join(words)!r}"
    return values[0], values[1], values[2]


def parse_text_answer(line: str) -> Parsed:  # noqa: PLR0911 - one return per kind of answer
    """An answer typed at the prompt.

    Returns:
        An :class:`Answer`, :data:`QUIT`, ``"help"``, or a hint about what was wrong.
    """
    words = line.strip().split()
    if not words:
        return "type an answer (y, n, push, move, skip, quit; help lists them)"
    word = words[0].lower()
    if word in ("y", "yes") and len(words) == 1:
        return Answer(kind="yes")
    if word in ("n", "no") and len(words) == 1:
        return Answer(kind="no")
    if word == "skip" and len(words) == 1:
        return Answer(kind="skip")
    if word in ("quit", "q") and len(words) == 1:
        return QUIT
    if word in ("help", "?") and len(words) == 1:
        return "help"
    if word == "push":
        if len(words) == 2 and words[1].lower() in _AXES:
            return Answer(kind="push", direction=_AXES[words[1].lower()])
        vector = _vector(words[1:], "push")
        if isinstance(vector, str):
            return vector + " (or +x, -x, +y, -y, +z, -z)"
        if math.hypot(*vector) == 0.0:
            return "push needs a direction of non-zero length"
        return Answer(kind="push", direction=vector)
    if word == "move":
        vector = _vector(words[1:], "move")
        return vector if isinstance(vector, str) else Answer(kind="move", position=vector)
    return f"unknown answer {line.strip()!r}; type help for the list"


def parse_json_answer(line: str) -> Parsed:
    """One line of the JSON-lines protocol: an :class:`Answer`, :data:`QUIT`, or an error message."""
    answer = parse_answer_line(line)
    if answer is None:
        return QUIT
    return answer.message if isinstance(answer, Invalid) else answer


def _pose_json(pose: Pose | None) -> dict[str, list[float]] | None:
    if pose is None:
        return None
    return {"position": list(pose.position), "orientation": list(pose.orientation)}


def event_json(event: Event, written: str | None = None) -> dict[str, Any]:
    """The protocol's JSON object for one event."""
    if isinstance(event, Ask):
        return {
            "event": "ask",
            "segment": event.segment,
            "action": event.action,
            "goal": _pose_json(event.goal),
            "group": event.group,
            "groups_left": event.groups_left,
            "feedback": event.feedback,
            "reason": event.reason,
        }
    if isinstance(event, Resolved):
        return {
            "event": "resolved",
            "segment": event.segment,
            "group": event.group,
            "goal": _pose_json(event.goal),
            "asked": event.asked,
        }
    if isinstance(event, Invalid):
        return {"event": "invalid", "message": event.message}
    return {"event": "done", "questions": event.questions, "written": written}


def _lines(stream: TextIO) -> Iterator[str]:
    return answer_lines(stream)


class FrontEnd(Protocol):
    """Shows events and gets answers."""

    def show(self, event: Event, session: Session) -> None:
        """Present one event."""

    def ask(self, session: Session) -> Answer | Quit:
        """Get an answer to ``session.pending``."""


def drive(
    session: Session, front: FrontEnd, warn: Callable[[str], None], note: Callable[[str], None]
) -> Done | None:
    """Run a session through a front end; None when the teacher quit (or the input ended).

    The session's warnings and remarks go to ``warn`` and ``note`` as they
    appear: on stderr, never into the protocol.
    """
    said = [0, 0]

    def flush() -> None:
        for k, (messages, say) in enumerate(((session.notes, warn), (session.remarks, note))):
            for message in messages[said[k] :]:
                say(message)
            said[k] = len(messages)

    def show(events: list[Event]) -> Done | None:
        flush()
        for event in events:
            if isinstance(event, Done):
                return event
            front.show(event, session)
        return None

    try:
        done = show(session.start())
        while done is None:
            answer = front.ask(session)
            if isinstance(answer, Quit):
                return None
            done = show(session.answer(answer))
    except LiraError:
        show(session.unsent)
        raise
    return done


class JsonLines:
    """``--protocol jsonl``: one JSON object per line on stdout, one answer per line on stdin."""

    def __init__(self, stdin: TextIO, stdout: TextIO) -> None:
        self.stdout = stdout
        self.answers = _lines(stdin)

    def emit(self, payload: dict[str, Any]) -> None:
        """Write one protocol line."""
        self.stdout.write(json.dumps(payload) + "\n")
        self.stdout.flush()

    def show(self, event: Event, session: Session) -> None:
        """Write one event as a protocol line."""
        self.emit(event_json(event))

    def ask(self, session: Session) -> Answer | Quit:
        """The next usable answer; a malformed line is an ``invalid`` event and the same question."""
        for line in self.answers:
            if not line.strip():
                continue
            answer = parse_json_answer(line)
            if not isinstance(answer, str):
                return answer
            self.show(Invalid(answer), session)
            assert session.pending is not None
            self.show(session.pending, session)
        return QUIT

    def run(self, session: Session) -> Done | None:
        """Drive the session; None when the teacher quit (or the input ended)."""
        return drive(session, self, warning_line, note_line)

    def finish(self, outcome: Outcome) -> None:
        """The protocol's last line, however the query ended; an error first, if one ended it."""
        if outcome.error is not None:
            self.emit({"event": "error", "message": outcome.error})
        self.emit({"event": "done", "questions": outcome.questions, "written": outcome.written})


class Viewing:
    """A front end that also shows every question live in Foxglove (``lira query --view``).

    Args:
        inner: The front end that asks (text prompt or JSON lines).
        live: The Foxglove server.
        radius: Radius (m) of a group, half the grouping distance.
    """

    def __init__(self, inner: TextPrompt | JsonLines, live: LiveView, radius: float) -> None:
        self.inner = inner
        self.live = live
        self.radius = radius

    def show(self, event: Event, session: Session) -> None:
        """Publish the question (or the goal resolved), then present the event."""
        if isinstance(event, Ask | Resolved):
            from ..view.content import question_view  # noqa: PLC0415 - only --view needs it

            segment = question_view(session, event)
            what = "asks" if isinstance(event, Ask) else "resolved"
            message = f"segment {event.segment}: lira {what}; {len(segment.groups)} group(s)"
            self.live.publish(segment, self.radius, message, time.time_ns())
        self.inner.show(event, session)

    def ask(self, session: Session) -> Answer | Quit:
        """The inner front end's answer."""
        return self.inner.ask(session)

    def run(self, session: Session) -> Done | None:
        """Drive the session through this front end."""
        return drive(session, self, warning_line, note_line)

    def finish(self, outcome: Outcome) -> None:
        """Report the end, and stop the server."""
        try:
            self.inner.finish(outcome)
        finally:
            self.live.stop()


def render_map(session: Session, width: int = 61, height: int = 17) -> list[str]:
    """A top-down (x forward, y left) view of the frames and the candidate goals."""
    points: list[tuple[str, FloatArray]] = [("base", [0.0, 0.0])]  # type: ignore[list-item]
    carried = session.carried
    frames = [(name, pose[:2, 3]) for name, pose in session.poses.items() if name not in carried]
    groups = session.groups
    proposed = session.proposed
    marks = [("*", proposed.position[:2])] if proposed is not None else []
    others = [g for g in groups if g is not proposed]
    marks += [(str(i) if i < 10 else "+", g.position[:2]) for i, g in enumerate(others, start=1)]
    everything = [p for _, p in points + frames + marks]
    xs = [float(p[0]) for p in everything]
    ys = [float(p[1]) for p in everything]
    x0, x1, y0, y1 = min(xs), max(xs), min(ys), max(ys)
    span = max(x1 - x0, y1 - y0, 0.1) * 1.1
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    grid = [[" "] * width for _ in range(height)]

    def place(x: float, y: float, text: str) -> None:
        # Up on the page is +x (away from the robot); left is +y. A goal straight
        # above a frame (a box on a box) goes in the nearest free cell beside it.
        col = round((0.5 - (y - cy) / span) * (width - 1))
        row = round((0.5 - (x - cx) / span) * (height - 1))
        for dc in (0, 1, -1, 2, -2):
            c = min(max(col + dc, 0), width - 1)
            r = min(max(row, 0), height - 1)
            if grid[r][c] == " ":
                grid[r][c] = text
                return
        grid[min(max(row, 0), height - 1)][min(max(col, 0), width - 1)] = text

    legend = []
    place(0.0, 0.0, "B")
    for i, (name, xy) in enumerate(frames):
        letter = chr(ord("a") + i) if i < 26 else "?"
        place(float(xy[0]), float(xy[1]), letter)
        legend.append(f"{letter} {name}")
    for mark, xy in marks:
        place(float(xy[0]), float(xy[1]), mark)
    border = "+" + "-" * width + "+"
    lines = [border, *("|" + "".join(row) + "|" for row in grid), border]
    lines.append(
        f"top view, {span:.2f} m across; up = +x, left = +y; B base, * proposed goal, 1-9 other goals"
    )
    lines.append(
        "  ".join(legend) + (f"  (in the gripper: {', '.join(carried)})" if carried else "")
    )
    return lines


class TextPrompt:
    """The default front end: a rich prompt on a terminal, plain lines otherwise."""

    def __init__(self, stdin: TextIO, stdout: TextIO, show_map: bool = True) -> None:
        self.stdin = stdin
        self.terminal = stdin.isatty() and stdout.isatty()
        self.console = Console(file=stdout, highlight=False, width=None if stdout.isatty() else 120)
        self.show_map = show_map
        self.answers = _lines(stdin)

    def _read(self) -> str | None:
        if self.terminal:
            try:
                return self.console.input("[bold]answer[/bold] \\[y/n/push/move/skip/quit/help]: ")
            except EOFError:
                return None
        self.console.print("answer [y/n/push/move/skip/quit/help]: ", end="", markup=False)
        line = next(self.answers, None)
        self.console.print(line if line is not None else "")
        return line

    def show(self, event: Event, session: Session) -> None:
        """Print one event."""
        if isinstance(event, Resolved):
            if event.group is None:
                self.console.print(f"segment {event.segment}: skipped, left unresolved")
                return
            how = "after asking" if event.asked else "without a question"
            assert event.goal is not None
            x, y, z = event.goal.position
            names = ", ".join(candidate_name(c) for c in event.group)
            self.console.print(
                f"segment {event.segment}: resolved {how}: goal {x:.3f} {y:.3f} {z:.3f} from {names}"
            )
        elif isinstance(event, Invalid):
            self.console.print(f"[yellow]{event.message}[/yellow]")
        elif isinstance(event, Ask):
            x, y, z = event.goal.position
            others = event.groups_left - 1
            self.console.print()
            self.console.print(
                f"[bold]segment {event.segment}[/bold] (ends with {event.action}): is this the goal?"
            )
            self.console.print(
                f"  proposed goal: x {x:.3f}  y {y:.3f}  z {z:.3f}  (in {session.model.base_frame})"
            )
            self.console.print(
                f"  it depends on: {', '.join(candidate_name(c) for c in event.group)}"
            )
            if event.reason:
                self.console.print(f"  why: {event.reason}", markup=False)
            self.console.print(
                f"  {others} other group{'s' if others != 1 else ''} of candidates "
                f"remain{'s' if others == 1 else ''}"
            )
            if self.show_map:
                for line in render_map(session):
                    self.console.print("  " + line, markup=False)

    def ask(self, session: Session) -> Answer | Quit:
        """The next usable answer; a hint and a new prompt for anything else."""
        while True:
            line = self._read()
            if line is None:
                return QUIT
            answer = parse_text_answer(line)
            if not isinstance(answer, str):
                return answer
            if answer == "help":
                self.console.print(TEXT_HELP, markup=False)
            else:
                self.console.print(f"[yellow]{answer}[/yellow]")

    def run(self, session: Session) -> Done | None:
        """Drive the session; None when the teacher quit (or the input ended)."""
        return drive(session, self, warning_line, note_line)

    def finish(self, outcome: Outcome) -> None:
        """A summary line on stderr when the query ran to its end (errors say themselves)."""
        if outcome.complete:
            note_line(text_summary(outcome))


def stdin_stdout() -> tuple[TextIO, TextIO]:
    """The current standard streams (tests swap them)."""
    return sys.stdin, sys.stdout


__all__ = [
    "QUIT",
    "JsonLines",
    "TextPrompt",
    "event_json",
    "parse_json_answer",
    "parse_text_answer",
    "render_map",
    "stdin_stdout",
]
