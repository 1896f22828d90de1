"""What ``lira query`` reads, where it writes and how it asks: every flag but the settings,
checked before anything is read."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import UsageError
from . import live as lv
from .options import STDOUT, Protocol, check_output, refuse_a_foreign_plan, refuse_to_replace

if TYPE_CHECKING:
    from ..demo.roles import RoleSpec


@dataclass(frozen=True)
class QueryRun:
    """What a query reads, where it writes and how it asks: every flag but the settings."""

    task: Path
    scene: Path
    at: float | None
    spec: RoleSpec
    protocol: Protocol
    show_map: bool
    out: Path | None
    dry_run: bool
    plan: Path | None
    view: bool
    view_port: int
    force: bool
    view_linger: float | None = None
    live: lv.LiveRun | None = None

    def check(self) -> None:
        """Refuse outputs over inputs, foreign files and channels taken, before anything is read."""
        if not self.dry_run:
            check_output(
                self.out or self.task, "--out" if self.out else "the task file", [self.scene]
            )
        if self.plan is not None:
            check_output(
                self.plan, "--plan", [self.scene, self.task, *([self.out] if self.out else [])]
            )
        if STDOUT in (self.task, self.scene):
            msg = "lira query reads the teacher's answers on standard input: give the task and the scene as files, not -"
            raise UsageError(msg)
        if self.protocol == "jsonl" and STDOUT in (self.out, self.plan):
            msg = "--protocol jsonl writes its events on standard output: give --out and --plan a file, not -"
            raise UsageError(msg)
        if not self.force:
            out = self.out
            if (
                out is not None
                and out != STDOUT
                and out.is_file()
                and out.resolve() != self.task.resolve()
            ):
                refuse_to_replace(out, "--out")
            if self.plan is not None and self.plan != STDOUT and self.plan.is_file():
                refuse_a_foreign_plan(self.plan)


__all__ = ["QueryRun"]
