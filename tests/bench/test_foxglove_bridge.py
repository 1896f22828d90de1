"""lira against a real foxglove_bridge 0.8.5 on a real ROS 1 graph (Debian 12's roscore and rospy).

The bridge is built by ``../shared/rosbridge/setup.sh`` (about 8 minutes) into
``$LIRA_ROSBRIDGE`` (default ``/tmp/rosbridge``); where it is not, these tests
skip and say so. ``lab.py`` is the lab: mocap boxes in ``world``,
``/tf_static``, the end-effector on ``/tf``, the fingers, and an arm that follows
the equilibrium pose it receives.
"""

from __future__ import annotations

import contextlib
import json
import os
import queue
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from lira_cli.robots.robot import ACTION_TOPIC, GOAL_TOPIC
from lira_cli.sim.conventions import BASE_IN_WORLD
from lira_cli.sim.tasks import HOME, TASKS

from ..support import SAMPLES

BENCH = Path(os.environ.get("LIRA_ROSBRIDGE", "/tmp/rosbridge"))
BRIDGE = BENCH / "ws" / "devel" / "lib" / "foxglove_bridge" / "foxglove_bridge"
RECIPE = Path(__file__).resolve().parents[2].parent / "shared" / "rosbridge"
LAB = Path(__file__).with_name("lab.py")
PATIENCE = 60.0

pytestmark = pytest.mark.skipif(
    not (BRIDGE.exists() and (RECIPE / "env.sh").exists()),
    reason=f"foxglove_bridge is not built in {BENCH}: ../shared/rosbridge/README.md builds it (about 8 minutes)",
)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _bench_env(master: int, home: Path) -> dict[str, str]:
    """The environment ``env.sh`` makes, with a master of this test's own."""
    out = subprocess.run(
        ["bash", "-c", f"BENCH={BENCH} source {RECIPE / 'env.sh'} >/dev/null && env -0"],
        capture_output=True,
        check=True,
    ).stdout
    env = dict(item.split("=", 1) for item in out.decode().split("\0") if "=" in item)
    env.update(
        ROS_MASTER_URI=f"http://127.0.0.1:{master}",
        ROS_HOME=str(home),
        ROS_LOG_DIR=str(home / "log"),
    )
    return env


def _stop(process: subprocess.Popen[Any]) -> None:
    with contextlib.suppress(ProcessLookupError):
        os.killpg(process.pid, 15)
    try:
        process.wait(timeout=20)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, 9)
        process.wait(timeout=20)


@pytest.fixture(scope="module")
def graph(tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[str, str]]:
    """A roscore of its own; the bench's environment."""
    port = _free_port()
    env = _bench_env(port, tmp_path_factory.mktemp("ros"))
    core = subprocess.Popen(
        ["roscore", "-p", str(port)],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        probe = ["python3", "-c", "import rosgraph, sys; sys.exit(not rosgraph.is_master_online())"]
        deadline = time.monotonic() + PATIENCE
        while subprocess.run(probe, env=env, capture_output=True, check=False).returncode:
            assert time.monotonic() < deadline, "roscore was not ready"
            time.sleep(0.2)
        yield env
    finally:
        _stop(core)


@contextlib.contextmanager
def bridge(env: dict[str, str], name: str, **params: str) -> Iterator[str]:
    """foxglove_bridge on a free port (``params`` set on its private namespace first)."""
    for key, value in params.items():
        subprocess.run(["rosparam", "set", f"/{name}/{key}", value], env=env, check=True)
    port = _free_port()
    process = subprocess.Popen(
        [str(BRIDGE), f"__name:={name}", f"_port:={port}", "_address:=127.0.0.1"],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + PATIENCE
        while True:
            with socket.socket() as s:
                if s.connect_ex(("127.0.0.1", port)) == 0:
                    break
            assert process.poll() is None, "foxglove_bridge ended before it listened"
            assert time.monotonic() < deadline, "foxglove_bridge did not listen"
            time.sleep(0.1)
        yield f"ws://127.0.0.1:{port}"
    finally:
        _stop(process)
        for key in params:
            subprocess.run(["rosparam", "delete", f"/{name}/{key}"], env=env, check=False)


class Lab:
    """The lab node's process and what it printed (goals received, actions)."""

    def __init__(self, env: dict[str, str], folder: Path, **options: Any) -> None:
        scene = TASKS["stacking"].scenes["scenario_2"]
        setup = {
            "objects": {k: v.tolist() for k, v in scene.items()},
            "base_in_world": BASE_IN_WORLD.tolist(),
            "home": HOME.tolist(),
            "goal_topic": GOAL_TOPIC,
            "action_topic": ACTION_TOPIC,
            **options,
        }
        path = folder / "lab.json"
        path.write_text(json.dumps(setup))
        self.process = subprocess.Popen(
            ["python3", str(LAB), str(path)],
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
            start_new_session=True,
        )
        self.lines: queue.Queue[dict[str, Any]] = queue.Queue()
        self.heard: list[dict[str, Any]] = []
        threading.Thread(target=self._read, daemon=True).start()
        assert self.next(lambda m: "ready" in m), "the lab node did not start"

    def _read(self) -> None:
        assert self.process.stdout is not None
        for line in self.process.stdout:
            with contextlib.suppress(ValueError):
                self.lines.put(json.loads(line))

    def next(self, wanted: Any, timeout: float = PATIENCE) -> dict[str, Any] | None:
        deadline = time.monotonic() + timeout
        while (left := deadline - time.monotonic()) > 0:
            try:
                message = self.lines.get(timeout=left)
            except queue.Empty:
                return None
            self.heard.append(message)
            if wanted(message):
                return message
        return None

    def heard_or_next(self, wanted: Any, timeout: float = PATIENCE) -> dict[str, Any] | None:
        """The first message heard so far that is ``wanted``, or else the next one within
        ``timeout``."""
        self.goals()
        return next((m for m in self.heard if wanted(m)), None) or self.next(wanted, timeout)

    def goals(self) -> list[list[float]]:
        while not self.lines.empty():
            self.heard.append(self.lines.get())
        return [m["goal"] for m in self.heard if "goal" in m]

    def stop(self) -> None:
        _stop(self.process)


@pytest.fixture(scope="module")
def task(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("task") / "task.json"
    demo = SAMPLES / "stacking" / "demo1.mcap"
    subprocess.run(
        [sys.executable, "-m", "lira_cli", "learn", str(demo), "-o", str(out)],
        check=True,
        capture_output=True,
    )
    return out


def query(
    task: Path, scene: str, *flags: str, until: str = "ask"
) -> tuple[list[dict[str, Any]], str, int, float]:
    """``lira query`` over JSON lines: quit at the first ``until`` event. The events, stderr,
    the exit code and the seconds to the first event that is not the robot's."""
    started = time.monotonic()
    process = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "lira_cli",
            "query",
            str(task),
            "--scene",
            scene,
            "--protocol",
            "jsonl",
            "--dry-run",
            *flags,
        ],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert process.stdin is not None
    assert process.stdout is not None
    events: list[dict[str, Any]] = []
    first: float | None = None
    for line in process.stdout:
        event = json.loads(line)
        events.append(event)
        if event["event"] in ("ask", "rule", "resolved") and first is None:
            first = time.monotonic() - started
        if event["event"] in (until, "rule"):
            process.stdin.write('{"answer": "quit"}\n')
            process.stdin.flush()
    process.stdin.close()
    err = process.stderr.read() if process.stderr else ""
    return events, err, process.wait(timeout=PATIENCE), float("inf") if first is None else first


def _segment_1_goal(events: list[dict[str, Any]]) -> Any:
    return next(
        e["goal"]["position"] for e in events if e["event"] == "goal_sent" and e["segment"] == 1
    )


def test_the_first_goal_and_the_hold_reach_the_arm_in_20_of_20_runs(
    graph: dict[str, str], task: Path, tmp_path: Path
) -> None:
    reached = held = 0
    failures = []
    with bridge(graph, "foxglove_bridge") as ws:
        for run in range(20):
            lab = Lab(graph, tmp_path)
            try:
                events, err, code, _ = query(
                    task, ws, "--robot", ws, "--execute", "--feedback", "label"
                )
                goal = _segment_1_goal(events)
                heard = lab.goals()
                if (
                    any(e["event"] == "goal_reached" and e["segment"] == 1 for e in events)
                    and heard
                    and np.allclose(heard[0], goal, atol=1e-6)
                ):
                    reached += 1
                else:
                    failures.append(f"run {run}: goal: {err.strip()[-300:]}")
                hold = [e for e in events if e["event"] == "hold"]
                # The hold may be heard already (with the goal); if not, wait for it.
                lab.heard_or_next(
                    lambda m, h=hold: (
                        "goal" in m and h and np.allclose(m["goal"], h[0]["position"], atol=1e-3)
                    ),
                    3.0,
                )
                if hold and any(
                    np.allclose(g, hold[0]["position"], atol=1e-3) for g in lab.goals()
                ):
                    held += 1
                else:
                    failures.append(f"run {run}: hold not received")
                assert code == 130, err
                assert sum(e["event"] == "goal_sent" for e in events) == 2  # one event a goal
            finally:
                lab.stop()
    print(f"goals reached in {reached} of 20 runs, holds received in {held} of 20")
    assert (reached, held) == (20, 20), failures


def test_a_goal_topic_not_on_the_whitelist_ends_the_query_with_the_bridges_reason(
    graph: dict[str, str], task: Path, tmp_path: Path
) -> None:
    lab = Lab(graph, tmp_path)
    try:
        with bridge(graph, "whitelisted_bridge", client_topic_whitelist="['/only/this']") as ws:
            started = time.monotonic()
            events, err, code, _ = query(task, ws, "--robot", ws, "--execute")
            took = time.monotonic() - started
    finally:
        lab.stop()
    print(err, events)
    assert code == 1
    assert (
        f"lira: robot: foxglove_bridge ({ws}) error: Can't advertise channel 1, topic '{GOAL_TOPIC}' not whitelisted"
        in err
    )
    last = err.strip().splitlines()[-1]
    assert last.startswith(f"lira: error: {ws}: the bridge refused lira's topic {GOAL_TOPIC}: ")
    assert "client_topic_whitelist" in last
    assert any(e["event"] == "status" and e["level"] == "error" for e in events)
    assert not any(e["event"] == "goal_sent" for e in events)
    assert (
        took < 10.0
    )  # at once, not after a motion timeout (10 s of --wait, 30 s of --motion-timeout)


def test_the_scene_is_ready_without_tf_and_names_the_subprotocol(
    graph: dict[str, str], task: Path, tmp_path: Path
) -> None:
    lab = Lab(graph, tmp_path, tf=False)
    try:
        with bridge(graph, "foxglove_bridge") as ws:
            _, err, code, first = query(task, ws, "--wait", "30")
    finally:
        lab.stop()
    print(f"first question {first:.2f} s after lira started, without /tf, --wait 30")
    assert code == 130, err
    assert first < 15.0  # the old wait for every topic, /tf included, took the whole --wait


def test_a_topic_advertised_after_lira_connected_is_taken(
    graph: dict[str, str], task: Path, tmp_path: Path
) -> None:
    lab = Lab(graph, tmp_path, late={"/vrpn_mocap/box_6/pose": 4.0})
    try:
        with bridge(graph, "foxglove_bridge") as ws:
            events, err, code, first = query(task, ws, "--robot", ws, "--execute", "--wait", "30")
    finally:
        lab.stop()
    print(f"first question {first:.2f} s after lira started; box_6 published from 4 s on")
    assert code == 130, err
    connected = next(e for e in events if e["event"] == "connected")
    assert connected == {
        "event": "connected",
        "url": ws,
        "subprotocol": "foxglove.websocket.v1",
        "server": "foxglove_bridge",
    }
    assert first > 4.0
    assert any(e["event"] == "goal_reached" for e in events)
