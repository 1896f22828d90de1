"""The literal types the models share, in a module that costs nothing to import (the CLI's
option types use them before any command runs)."""

from __future__ import annotations

from typing import Literal

Action = Literal["grasp", "release", "none"]
Reason = Literal["variance", "manipulated", "manipulation-prior", "degenerate-pair", "feedback"]
EventKind = Literal["grasp", "release"]
#: How the teacher answers: yes/no, a direction, or a position.
Feedback = Literal["label", "push", "move"]
AnswerKind = Literal["yes", "no", "push", "move", "skip"]
