"""The stacking task learned once for the live tests: from the sample, and from a kinesthetic
demonstration on the physical arm."""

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


@pytest.fixture(scope="session")
def kinesthetic(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The task learned from a kinesthetic demonstration of scenario 1 on the physical Panda,
    recorded with the topics the simulated robot serves (mocap boxes, the arm's TF) in an
    MCAP file; copy it before a query writes it."""
    pytest.importorskip("mujoco", reason="the physical robot needs mujoco (lira-cli[sim])")
    from lira_cli.robots.physics.kinesthetic import record

    folder = tmp_path_factory.mktemp("kinesthetic")
    record(folder / "demo.mcap", "mcap")
    out = folder / "stacking.json"
    result = Lira()("learn", folder / "demo.mcap", "-o", out)
    assert result.exit_code == 0, result.stderr
    return out
