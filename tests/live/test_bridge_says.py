"""What the bridge says reaches the user, and what lira publishes reaches the arm: the
``connected`` line, every status, a refused advertisement ending the query at once, the goal
published until it is replaced, and a scene that does not wait for topics it can do without.

The relay of ``servers.old_bridge`` stands in for foxglove_bridge 0.8 (its subprotocol, its
whitelist status); ``tests/bench`` checks the same against the real bridge."""

from __future__ import annotations

import time
from pathlib import Path

from lira_cli.robots.robot import GOAL_TOPIC
from tests.live.servers import old_bridge, sim_robot
from tests.support import Lira, query_jsonl


def test_the_negotiated_subprotocol_and_the_server_are_said_and_the_goal_is_streamed(
    lira: Lira, stacking: Path
) -> None:
    with sim_robot() as robot, old_bridge(robot.address) as relay:
        result = lira(
            "query", stacking, "--scene", relay, "--robot", relay, "--execute", "--dry-run",
            stdin="quit\n",
        )  # fmt: skip
        assert result.exit_code == 130, result.stderr
        first = result.stderr.splitlines()[0]
        assert (
            first
            == f"lira: robot: connected to {relay} (foxglove.websocket.v1, lira simulated robot)"
        )
        # segment 1's goal, segment 2's proposed goal (asked there), then the hold: three
        # goals, each published again and again (a goal_sent line for each goal only)
        assert robot.arm.goals == 3
        assert robot.arm.goal_messages > 2 * robot.arm.goals
        assert result.stderr.count("robot: goal sent:") == 2

    with sim_robot() as robot:  # the arm at home again
        result, said = query_jsonl(
            lira,
            [
                stacking,
                "--scene",
                robot.address,
                "--robot",
                robot.address,
                "--execute",
                "--dry-run",
            ],
            ["quit"],
        )
        assert said[0] == {
            "event": "connected",
            "url": robot.address,
            "subprotocol": "foxglove.sdk.v1",
            "server": "lira simulated robot",
        }
        assert [e["event"] for e in said].count("goal_sent") == 2


def test_a_goal_topic_the_bridge_refuses_ends_the_query_at_once_naming_the_whitelist(
    lira: Lira, stacking: Path
) -> None:
    with sim_robot() as robot, old_bridge(robot.address, whitelist="/only/this") as relay:
        started = time.monotonic()
        result, said = query_jsonl(
            lira, [stacking, "--scene", relay, "--robot", relay, "--execute", "--dry-run"], []
        )
        took = time.monotonic() - started
    refusal = f"Can't advertise channel 1, topic '{GOAL_TOPIC}' not whitelisted"
    assert result.exit_code == 1
    lines = result.stderr.strip().splitlines()
    assert f"lira: robot: lira simulated robot ({relay}) error: {refusal}" in lines
    assert lines[-1].startswith(
        f"lira: error: {relay}: the bridge refused lira's topic {GOAL_TOPIC}: {refusal}; allow the topic in foxglove_bridge's client_topic_whitelist parameter"
    )
    kinds = [e["event"] for e in said]
    assert kinds[0] == "connected"
    assert {"event": "status", "url": relay, "level": "error", "message": refusal} in said
    assert kinds[-2:] == ["error", "done"]
    assert "goal_sent" not in kinds
    assert robot.arm.goal_messages == 0
    assert took < 10.0  # the default --wait is 10 s, --motion-timeout 30 s: it did not wait


def test_a_live_scene_without_tf_is_ready_without_waiting_for_it(
    lira: Lira, stacking: Path
) -> None:
    # Every frame comes from its mocap topic and /tf_static: /tf is never needed.
    with sim_robot() as robot, old_bridge(robot.address, hide={"/tf"}) as relay:
        started = time.monotonic()
        result, said = query_jsonl(
            lira, [stacking, "--scene", relay, "--wait", "60", "--dry-run"], ["quit"]
        )
        took = time.monotonic() - started
    assert result.exit_code == 130, result.stderr
    assert any(e["event"] in ("ask", "rule") for e in said)
    assert took < 30.0  # waiting for every topic, /tf included, took the whole --wait (60 s)
    assert said[-1]["event"] == "done"
