"""What `lira learn` writes for every sample task, against task files committed before a refactor."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.support import ROOT, Lira, sample_demos, sample_flags

GOLDEN = Path(__file__).resolve().parent / "golden"


@pytest.mark.parametrize("name", ["boxes", "cucumber_box", "cup", "fruit"])
def test_learn_writes_the_golden_task_file(
    lira: Lira, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, name: str
) -> None:
    monkeypatch.chdir(ROOT)  # demonstrations are recorded by the path given
    demos = [p.relative_to(ROOT) for p in sample_demos(name)]
    out = tmp_path / "task.json"

    result = lira("learn", *demos, "-o", out, *sample_flags(name))

    assert result.exit_code == 0, result.stderr
    written = json.loads(out.read_text())
    golden = json.loads((GOLDEN / f"{name}.task.json").read_text())
    written.pop("lira_version")
    golden.pop("lira_version")
    assert written == golden
