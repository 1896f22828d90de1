"""``--protocol jsonl``: the query's events as JSON lines on stdout, answers as JSON lines on stdin."""

from __future__ import annotations

import json
from collections.abc import Iterator
from typing import Any, TextIO

from ..model import Answer, Pose
from ..query import Ask, AskRule, Event, Invalid, Resolved, Session
from ..query.answers import answer_lines
from .answers import QUIT, Quit, parse_json_answer
from .querying import FrontEnd, Outcome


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
    if isinstance(event, AskRule):
        return {
            "event": "rule",
            "segments": event.segments,
            "relation": event.relation,
            "description": event.description,
            "frames": event.frames,
            "goals": [_pose_json(g) for g in event.goals],
            "groups": event.groups,
            "question": event.question,
            "feedback": event.feedback,
            "reason": event.reason,
        }
    if isinstance(event, Resolved):
        resolved = {
            "event": "resolved",
            "segment": event.segment,
            "group": event.group,
            "goal": _pose_json(event.goal),
            "asked": event.asked,
        }
        # Only a segment a confirmed rule settled says which (the id of its rule).
        return resolved if event.rule is None else {**resolved, "rule": event.rule}
    if isinstance(event, Invalid):
        return {"event": "invalid", "message": event.message}
    return {"event": "done", "questions": event.questions, "written": written}


def lines(stream: TextIO) -> Iterator[str]:
    """The lines of ``stream``, without their newlines (bytes that are not UTF-8 replaced)."""
    return answer_lines(stream)


class JsonLines(FrontEnd):
    """``--protocol jsonl``: one JSON object per line on stdout, one answer per line on stdin."""

    def __init__(self, stdin: TextIO, stdout: TextIO) -> None:
        self.stdout = stdout
        self.answers = lines(stdin)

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
            standing = session.pending_rule or session.pending
            assert standing is not None
            self.show(standing, session)
        return QUIT

    def finish(self, outcome: Outcome) -> None:
        """The protocol's last line, however the query ended; an error first, if one ended it."""
        if outcome.error is not None:
            self.emit({"event": "error", "message": outcome.error})
        self.emit({"event": "done", "questions": outcome.questions, "written": outcome.written})


__all__ = ["JsonLines", "event_json", "lines"]
