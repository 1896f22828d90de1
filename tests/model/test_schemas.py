"""The task model as a public contract: schema generated from the models, files that validate."""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import pytest

from lira_cli.model.schemas import SCHEMAS, render
from tests.support import ROOT, SAMPLES, Lira, load


def test_the_committed_schemas_match_the_models() -> None:
    for name in SCHEMAS:
        committed = (ROOT / "schemas" / name).read_text(encoding="utf-8")
        assert committed == render(name), (
            f"schemas/{name} is stale: run python -m lira_cli.model.schemas schemas"
        )


@pytest.mark.parametrize("name", ["boxes", "cucumber_box"])
def test_a_learned_task_validates_against_the_schema(learned: dict[str, Path], name: str) -> None:
    schema = json.loads((ROOT / "schemas" / "task.schema.json").read_text())

    jsonschema.validate(load(learned[name]), schema)


def test_the_contract_fields_are_spelled_as_documented(lira: Lira, tmp_path: Path) -> None:
    out = tmp_path / "task.json"
    assert lira("learn", SAMPLES / "cup" / "demo1.mcap", "-o", out).exit_code == 0
    task = load(out)

    assert {
        "schema_version",
        "base_frame",
        "frames",
        "parameters",
        "demonstrations",
        "segments",
        "history",
    } <= set(task)
    demo = task["demonstrations"][0]
    assert {"source", "sha256", "duration", "events"} <= set(demo)
    assert set(demo["events"][0]) == {"time", "kind"}
    segment = task["segments"][0]
    assert {"index", "action_at_end", "gripper_closed", "duration", "candidates"} <= set(segment)
    candidate = segment["candidates"][0]
    assert {"frames", "relative_goal", "variance", "rotation_spread", "status", "reason"} <= set(
        candidate
    )
    assert set(candidate["relative_goal"]) == {"position", "orientation"}
    assert segment["index"] == 1
