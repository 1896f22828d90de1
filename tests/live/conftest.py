"""The stacking sample learned once for the live tests (the only task they need)."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.support import SAMPLES, Lira


@pytest.fixture(scope="session")
def stacking(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The stacking sample's task (copy it before a query writes it)."""
    out = tmp_path_factory.mktemp("live") / "stacking.json"
    result = Lira()("learn", SAMPLES / "stacking" / "demo1.mcap", "-o", out)
    assert result.exit_code == 0, result.stderr
    return out
