"""What `lira learn` writes for every sample task, against task files committed before a refactor.

Numbers may differ in their last bits (the candidates are computed in one
vectorised pass, which rounds differently than one candidate at a time);
everything else must be the same.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest

from tests.support import ROOT, Lira, sample_demos, sample_flags

GOLDEN = Path(__file__).resolve().parent / "golden"


def differences(written: Any, golden: Any, where: str = "") -> list[str]:
    """Where two JSON documents differ, numbers compared to 1e-9 relative (1e-12 absolute)."""
    if isinstance(golden, dict) and isinstance(written, dict):
        if written.keys() != golden.keys():
            return [f"{where}: keys {sorted(written)} != {sorted(golden)}"]
        return [d for k in golden for d in differences(written[k], golden[k], f"{where}.{k}")]
    if isinstance(golden, list) and isinstance(written, list):
        if len(written) != len(golden):
            return [f"{where}: {len(written)} items != {len(golden)}"]
        return [
            d
            for i, (w, g) in enumerate(zip(written, golden, strict=True))
            for d in differences(w, g, f"{where}[{i}]")
        ]
    if (
        isinstance(golden, float)
        and isinstance(written, (int, float))
        and not isinstance(written, bool)
    ):
        close = math.isclose(written, golden, rel_tol=1e-9, abs_tol=1e-12)
        return [] if close else [f"{where}: {written!r} != {golden!r}"]
    return (
        []
        if written == golden and type(written) is type(golden)
        else [f"{where}: {written!r} != {golden!r}"]
    )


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
    assert differences(written, golden) == []
