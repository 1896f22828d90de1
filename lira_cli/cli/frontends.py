"""The front ends of a query session, and the one that also shows it live.

:class:`~.prompt.TextPrompt` and :class:`~.jsonl.JsonLines` ask the teacher;
:class:`Viewing` wraps either and publishes every question to Foxglove. They
only translate: events of :class:`~lira_cli.query.Session` out, answers in.
None of them decides anything about the task.
"""

from __future__ import annotations

import sys
import time
from typing import TYPE_CHECKING, TextIO

from ..errors import plural
from ..model import Answer
from ..query import Ask, AskRule, Event, Resolved, Session
from .answers import Quit
from .jsonl import JsonLines
from .options import Protocol
from .output import note_line
from .prompt import TextPrompt
from .querying import FrontEnd, Outcome

if TYPE_CHECKING:
    from ..view.live import LiveView


class Viewing(FrontEnd):
    """A front end that also shows every question live in Foxglove (``lira query --view``).

    Args:
        inner: The front end that asks (text prompt or JSON lines).
        live: The Foxglove server.
        radius: Radius (m) of a group (:attr:`QuerySettings.group_radius`).
        linger: Seconds to serve the final state after the query (``--view-linger``);
            None: while a viewer is connected.
    """

    def __init__(
        self, inner: FrontEnd, live: LiveView, radius: float, linger: float | None = None
    ) -> None:
        self.inner = inner
        self.live = live
        self.radius = radius
        self.linger = linger

    def show(self, event: Event, session: Session) -> None:
        """Publish the question (or the goal resolved), then present the event."""
        shown = event.first if isinstance(event, AskRule) else event
        if isinstance(shown, Ask | Resolved):
            from ..view.content import question_view  # noqa: PLC0415 - only --view needs it

            segment = question_view(session, shown)
            what = "asks" if isinstance(shown, Ask) else "resolved"
            what = "asks a rule first at" if isinstance(event, AskRule) else what
            message = (
                f"segment {shown.segment}: lira {what}; {plural(len(segment.groups), 'group')}"
            )
            self.live.publish(segment, self.radius, message, time.time_ns())
        self.inner.show(event, session)

    def ask(self, session: Session) -> Answer | Quit:
        """The inner front end's answer."""
        return self.inner.ask(session)

    def finish(self, outcome: Outcome) -> None:
        """Report the end, serve the final state while a viewer looks (or ``linger`` s), stop."""
        try:
            self.inner.finish(outcome)
            self.live.linger(self.linger, note_line)
        finally:
            self.live.stop()


def stdin_stdout() -> tuple[TextIO, TextIO]:
    """The current standard streams (tests swap them)."""
    return sys.stdin, sys.stdout


def asking_front(protocol: Protocol, stdin: TextIO, stdout: TextIO, show_map: bool) -> FrontEnd:
    """The front end that asks the teacher in ``protocol``."""
    return JsonLines(stdin, stdout) if protocol == "jsonl" else TextPrompt(stdin, stdout, show_map)


__all__ = ["Protocol", "Viewing", "asking_front", "stdin_stdout"]
