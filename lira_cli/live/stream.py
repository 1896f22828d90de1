"""The goal lira commands, published again and again until it is replaced, as a teleoperation or
planning node streams the equilibrium pose of a Cartesian impedance controller.

A message published once can be lost on its way to the arm: foxglove_bridge
on ROS 1 makes a plain ROS publisher for a client's channel, and subscribers
connect to a new publisher asynchronously, so what it publishes before they
are connected is gone (the first goal, in 16 of 20 runs on a real bridge). A
goal published at :data:`RATE` reaches the arm within one period of its
subscriber connecting, and the controller takes the same equilibrium again as
no change. The last goal (the hold) is published for :data:`LINGER` seconds
more before the topic is unadvertised, since unadvertising ends the bridge's
publisher, and with it what it had not yet delivered.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ..geometry.transforms import FloatArray
from ..model import TaskModel
from .client import FoxgloveClient, LiveError
from .settings import RobotSettings

#: How often (Hz) the goal is published again.
RATE = 10.0
#: How long (s) the last goal is still published after it was set, before the stream stops.
LINGER = 0.5

Fields = Callable[[Sequence[float], Sequence[float]], dict[str, Any]]


class GoalStream:
    """Publishes the goal last set on ``topic`` every ``1 / rate`` seconds, stamped anew.

    Args:
        client: The connection (the topic advertised on it).
        topic: The goal topic.
        fields: The message's fields for a position and orientation (stamped now).
        rate: Publications a second.
    """

    def __init__(self, client: FoxgloveClient, topic: str, fields: Fields, rate: float = RATE):
        self.client = client
        self.topic = topic
        self.fields = fields
        self.period = 1.0 / rate
        self.pose: tuple[tuple[float, ...], tuple[float, ...]] | None = None
        self.set_at = -float("inf")
        self.published = 0
        self._lock = threading.Lock()
        self._stopped = threading.Event()
        self._thread: threading.Thread | None = None

    def set(self, position: Sequence[float], orientation: Sequence[float]) -> None:
        """Publish this goal now, and from now on instead of the one before.

        Raises:
            LiveError: The connection is lost.
        """
        pose = (tuple(map(float, position)), tuple(map(float, orientation)))
        with self._lock:
            self.pose = pose
            self.set_at = time.monotonic()
            self._publish(pose)
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, name="lira goal stream", daemon=True)
            self._thread.start()

    def _publish(self, pose: tuple[tuple[float, ...], tuple[float, ...]]) -> None:
        self.client.publish(self.topic, self.fields(*pose))
        self.published += 1

    def _run(self) -> None:
        while not self._stopped.wait(self.period):
            with self._lock:
                if self.pose is None:
                    continue
                try:
                    self._publish(self.pose)
                except LiveError:
                    return  # the query's own wait says that the connection was lost

    def stop(self) -> None:
        """Stop publishing, once the last goal has been published for :data:`LINGER` seconds."""
        if self._thread is None:
            return
        rest = self.set_at + LINGER - time.monotonic()
        if rest > 0 and self.client.lost is None:
            time.sleep(rest)
        self._stopped.set()
        self._thread.join(timeout=2.0)


def workspace(model: TaskModel, margin: float) -> tuple[FloatArray, FloatArray]:
    """The box (lower, upper corners) around every demonstrated end-effector goal, with a margin."""
    goals = [s.ee_goal.position for d in model.demonstrations for s in d.segments]
    points = np.array(goals, dtype=np.float64).reshape(-1, 3)
    return points.min(axis=0) - margin, points.max(axis=0) + margin


def advertise_topics(client: FoxgloveClient, settings: RobotSettings) -> None:
    """Advertise the goal and action topics: at connect time, so that the bridge's
    publishers have their subscribers long before the first goal."""
    client.advertise(settings.goal_topic, "geometry_msgs/PoseStamped")
    client.advertise(settings.action_topic, "std_msgs/String")


def pose_fields(position: Any, orientation: Any, base: str) -> dict[str, Any]:
    """A ``geometry_msgs/PoseStamped`` in ``base``, stamped now."""
    ns = time.time_ns()
    return {
        "header": {"stamp": {"sec": ns // 10**9, "nanosec": ns % 10**9}, "frame_id": base},
        "pose": {
            "position": dict(zip("xyz", map(float, position), strict=True)),
            "orientation": dict(zip("xyzw", map(float, orientation), strict=True)),
        },
    }


__all__ = ["LINGER", "RATE", "GoalStream", "advertise_topics", "pose_fields", "workspace"]
