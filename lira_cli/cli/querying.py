"""A query session run through a front end, and what it writes when it ends."""

from __future__ import annotations

import gc
import sys
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from pydantic import BaseModel

from ..errors import LiraError, QuitRequested, plural
from ..geometry.transforms import FloatArray
from ..model import Answer, Progress
from ..model.files import save_together
from ..query import Done, Event, Session
from .answers import Quit
from .output import note_line, warning_line


@dataclass
class Outcome:
    """How a query ended, for the front end to report.

    Attributes:
        questions: Questions asked.
        written: The task file written, None when none was.
        complete: Every segment was handled and every output written.
        unresolved: Segments the teacher skipped.
        dry_run: ``--dry-run`` was given.
        plan: The plan file asked for.
    """

    questions: int = 0
    written: str | None = None
    complete: bool = False
    unresolved: list[int] = field(default_factory=list)
    dry_run: bool = False
    plan: Path | None = None
    #: What ended the query with an error, for a front end to report on its own channel.
    error: str | None = None


class FrontEnd(ABC):
    """A front end: it shows the session's events, gets the teacher's answers, and says how
    the query ended."""

    @abstractmethod
    def show(self, event: Event, session: Session) -> None:
        """Present one event."""

    @abstractmethod
    def ask(self, session: Session) -> Answer | Quit:
        """Get an answer to ``session.pending``."""

    @abstractmethod
    def finish(self, outcome: Outcome) -> None:
        """Report the end of the query, whatever it was."""

    def observe(self, session: Session) -> dict[str, FloatArray] | None:
        """Live: the frames' poses after a segment was executed (None: as the session moved them)."""
        return None

    def run(self, session: Session) -> Done | None:
        """Ask until the session is done; None when the teacher quit (or the input ended).

        The session's warnings and remarks go to stderr as they appear, never into the protocol.
        """
        return drive(session, self, warning_line, note_line)


def drive(
    session: Session, front: FrontEnd, warn: Callable[[str], None], note: Callable[[str], None]
) -> Done | None:
    """Run a session through a front end; None when the teacher quit (or the input ended).

    The session's warnings and remarks go to ``warn`` and ``note`` as they appear.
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
            if session.paused:  # live: the segment was executed; the scene is read again
                done = show(session.proceed(front.observe(session)))
                continue
            answer = front.ask(session)
            if isinstance(answer, Quit):
                return None
            done = show(session.answer(answer))
    except LiraError:
        show(session.unsent)
        raise
    return done


@dataclass(frozen=True)
class Outputs:
    """Where a query writes.

    Attributes:
        task: The task file queried.
        out: ``--out``: write the task here (even when nothing changed).
        dry_run: Write no task file.
        plan: ``--plan``: write the plan here.
        answers_before: Answers the task held before the query.
        progress_before: Stopped queries the task held before.
    """

    task: Path
    out: Path | None
    dry_run: bool
    plan: Path | None
    answers_before: int
    progress_before: list[Progress] = field(default_factory=list)

    def write(self, session: Session, outcome: Outcome, *, complete: bool = True) -> None:
        """The updated task (when the query changed it, or with ``--out``) and, when the
        query is complete, the plan."""
        model = session.saved_model()
        changed = (
            len(session.model.history) > self.answers_before
            or model.progress != self.progress_before
        )
        target = self.out or self.task
        documents: list[tuple[BaseModel, Path]] = []
        if not self.dry_run and (changed or self.out is not None):
            documents.append((model, target))
        if complete and self.plan is not None:
            documents.append((session.plan_document(str(self.task)), self.plan))
        # All of them or, when one cannot be written (a full disk), none.
        save_together(documents)
        if not self.dry_run and (changed or self.out is not None):
            outcome.written = str(target)


def run_query(session: Session, front: FrontEnd, outputs: Outputs) -> None:
    """Run the session, write its outputs, and let the front end report how it ended.

    Raises:
        QuitRequested: The teacher quit, or the input ended (nothing is written).
        LiraError: A scene dead end or a failed write (after the front end reported).
    """
    outcome = Outcome(dry_run=outputs.dry_run, plan=outputs.plan)
    # The task lives as long as the query: no answer waits for a full garbage collection
    # that walks its tens of thousands of candidates.
    gc.freeze()
    try:
        interrupted = False
        try:
            done = front.run(session)
        except KeyboardInterrupt:
            done, interrupted = None, True
        except LiraError as err:
            if err.keeps_progress:  # a lost robot: what was resolved is kept, as with a quit
                outputs.write(session, outcome, complete=False)
            raise
        if done is None:
            # What was resolved is kept: the same query resumes after it.
            outputs.write(session, outcome, complete=False)
            answers = len(session.model.history) - outputs.answers_before
            said = f"stopped after {plural(answers, 'answer')}"
            if interrupted and sys.stderr.isatty():
                sys.stderr.write("\n")  # the line starts below the ^C the terminal echoed
            if outcome.written:
                msg = f"{said}; wrote {outcome.written}: the same query resumes after segment {len(session.executed)}"
            else:
                msg = f"{said}; nothing written"
            raise QuitRequested(msg)
        outputs.write(session, outcome)
        outcome.complete = True
    except LiraError as err:
        if err.is_failure:
            outcome.error = err.message
        raise
    finally:
        gc.unfreeze()
        outcome.questions = session.questions
        outcome.unresolved = [p.index for p in session.plan if p.status == "unresolved"]
        front.finish(outcome)


def text_summary(outcome: Outcome) -> str:
    """The text prompt's last line: questions, skipped segments, what was written."""
    summary = plural(outcome.questions, "question")
    unresolved = outcome.unresolved
    if unresolved:
        summary += f", segment{'s' if len(unresolved) > 1 else ''} {', '.join(map(str, unresolved))} left unresolved"
    summary += (
        f"; wrote {outcome.written}"
        if outcome.written
        else ("; --dry-run: nothing written" if outcome.dry_run else "; nothing new to write")
    )
    if outcome.plan is not None:
        summary += f"; plan in {outcome.plan}"
    return summary


__all__ = ["FrontEnd", "Outcome", "Outputs", "drive", "run_query", "text_summary"]
