"""The text prompt of a query: each question with a top-down map, answers typed as words."""

from __future__ import annotations

from typing import TextIO

from rich.console import Console

from ..geometry.transforms import FloatArray
from ..model import Answer
from ..model.answers import ANSWERS
from ..query import Ask, AskRule, Event, Invalid, Resolved, Session
from .answers import QUIT, TEXT_HELP, Quit, parse_text_answer
from .jsonl import lines
from .output import note_line
from .querying import FrontEnd, Outcome, text_summary
from .render import group_names


def render_map(session: Session, width: int = 61, height: int = 17) -> list[str]:
    """A top-down (x forward, y left) view of the frames and the candidate goals."""
    points: list[tuple[str, FloatArray]] = [("base", [0.0, 0.0])]  # type: ignore[list-item]
    carried = session.world.carried
    frames = [
        (name, pose[:2, 3]) for name, pose in session.world.poses.items() if name not in carried
    ]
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


class TextPrompt(FrontEnd):
    """The default front end: a rich prompt on a terminal, plain lines otherwise."""

    def __init__(self, stdin: TextIO, stdout: TextIO, show_map: bool = True) -> None:
        self.stdin = stdin
        self.terminal = stdin.isatty() and stdout.isatty()
        piped = not stdout.isatty()  # then lines are whole, as a program reading them expects
        self.console = Console(
            file=stdout, highlight=False, width=120 if piped else None, soft_wrap=piped
        )
        self.show_map = show_map
        self.answers = lines(stdin)

    def _read(self) -> str | None:
        if self.terminal:
            try:
                return self.console.input(f"[bold]answer[/bold] \\[{ANSWERS.prompt_choices()}]: ")
            except EOFError:
                return None
        self.console.print(f"answer [{ANSWERS.prompt_choices()}]: ", end="", markup=False)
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
            names = group_names(event.group)
            rule = f" (rule {event.rule})" if event.rule is not None else ""
            self.console.print(
                f"segment {event.segment}: resolved {how}{rule}: goal {x:.3f} {y:.3f} {z:.3f} from {names}"
            )
        elif isinstance(event, Invalid):
            self.console.print(f"[yellow]{event.message}[/yellow]")
        elif isinstance(event, AskRule):
            self._show_rule(event, session)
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
            self.console.print(f"  it depends on: {group_names(event.group)}")
            if event.reason:
                self.console.print(f"  why: {event.reason}", markup=False)
            self.console.print(
                f"  {others} other group{'s' if others != 1 else ''} of candidates "
                f"remain{'s' if others == 1 else ''}"
            )
            if self.show_map:
                for line in render_map(session):
                    self.console.print("  " + line, markup=False)

    def _show_rule(self, event: AskRule, session: Session) -> None:
        """A rule question: the segments, the goal each would get, why it is asked."""
        self.console.print()
        self.console.print(f"[bold]{event.question}[/bold]", highlight=False)
        for segment, goal, group in zip(event.segments, event.goals, event.groups, strict=True):
            x, y, z = goal.position
            names = group_names(group)
            self.console.print(
                f"  segment {segment}: goal x {x:.3f}  y {y:.3f}  z {z:.3f}  from {names}",
                markup=False,
            )
        self.console.print(f"  why: {event.reason}", markup=False)
        self.console.print(
            f"  y: each is right; n: not all (then each segment is asked); a push, a move or "
            f"skip answers segment {event.segments[0]} alone, whose goal the arm is at",
            markup=False,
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

    def finish(self, outcome: Outcome) -> None:
        """A summary line on stderr when the query ran to its end (errors say themselves)."""
        if outcome.complete:
            note_line(text_summary(outcome))


__all__ = ["TextPrompt", "render_map"]
