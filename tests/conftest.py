"""Fixtures: the CLI in-process, an empty working directory, the sample tasks learned once.

Helpers that are not fixtures are in :mod:`tests.support`.
"""

from __future__ import annotations

import os
import signal
from collections.abc import Iterator
from pathlib import Path

import pytest

from lira_cli.sim.tasks import TASKS
from tests.support import Lira, sample_demos, sample_flags

# MuJoCo renders pictures headless (EGL) when MUJOCO_GL says so as it is first imported, which
# a test module's importorskip may do before lira's physics sets it.
os.environ.setdefault("MUJOCO_GL", "egl")


@pytest.fixture(autouse=True)
def _own_working_directory(
    tmp_path_factory: pytest.TempPathFactory, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Every test runs in an empty working directory of its own: a command that writes its
    default output (``task.json``) never meets one left in the checkout by the quick start,
    or written by another test."""
    monkeypatch.chdir(tmp_path_factory.mktemp("cwd"))


@pytest.fixture
def lira() -> Lira:
    """Run lira in-process."""
    return Lira()


@pytest.fixture
def ctrl_c() -> Iterator[None]:
    """Ctrl-C raises KeyboardInterrupt, as in a terminal, also where the tests were started
    with SIGINT ignored (a background job of a script: Python then installs no handler)."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


@pytest.fixture
def chdir_tmp(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """Run in an empty directory (for default output names)."""
    monkeypatch.chdir(tmp_path)
    return tmp_path


@pytest.fixture(scope="session")
def learned(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Every sample task learned once, with its flags (cucumber_box with --pairs).

    Shared by every test: copy a task (:func:`tests.support.copy_task`) before changing it.
    """
    folder = tmp_path_factory.mktemp("learned")
    tasks = {}
    for name in TASKS:
        out = folder / f"{name}.json"
        result = Lira()("learn", *sample_demos(name), "-o", out, *sample_flags(name))
        assert result.exit_code == 0, result.stderr
        tasks[name] = out
    return tasks
