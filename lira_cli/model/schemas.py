"""The JSON Schemas under ``schemas/``, generated from the pydantic models.

``python -m lira_cli.schemas schemas/`` writes them; a test fails when the
committed files differ from what the models generate.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .task import model_schema, plan_schema, scene_schema

#: File name to the function that generates its schema.
SCHEMAS: dict[str, Callable[[], dict[str, Any]]] = {
    "task.schema.json": model_schema,
    "scene.schema.json": scene_schema,
    "plan.schema.json": plan_schema,
}


def render(name: str) -> str:
    """The text of one schema file."""
    return json.dumps(SCHEMAS[name](), indent=2, sort_keys=False) + "\n"


def main(argv: list[str] | None = None) -> None:
    """Write every schema into the folder given (default ``schemas``)."""
    args = sys.argv[1:] if argv is None else argv
    folder = Path(args[0] if args else "schemas")
    folder.mkdir(parents=True, exist_ok=True)
    for name in SCHEMAS:
        (folder / name).write_text(render(name), encoding="utf-8")
        print(folder / name)


if __name__ == "__main__":
    main()
