"""The JSON Schemas under ``schemas/``, generated from the pydantic models.

``python -m lira_cli.model.schemas schemas/`` writes them; a test fails when the
committed files differ from what the models generate.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from pydantic import BaseModel

from .task import Plan, SceneFile, TaskModel


def _schema(model: type[BaseModel], title: str) -> dict[str, Any]:
    schema = model.model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = title
    return schema


def model_schema() -> dict[str, Any]:
    """JSON Schema of the task model."""
    return _schema(TaskModel, "lira task model")


def scene_schema() -> dict[str, Any]:
    """JSON Schema of a scene file."""
    return _schema(SceneFile, "lira scene")


def plan_schema() -> dict[str, Any]:
    """JSON Schema of a plan written by ``lira query --plan``."""
    return _schema(Plan, "lira plan")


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
