"""A simulated robot behind a Foxglove WebSocket server, as ``foxglove_bridge`` serves one.

``python -m lira_cli.robots --task stacking --scene scenario_2`` serves, with
the Foxglove SDK's server, what a franka setup publishes: motion-capture
``PoseStamped`` objects (``/vrpn_mocap/NAME/pose`` in ``world``), the
end-effector on ``/tf`` (``panda_link0 -> panda_hand_tcp``) and, with
``--franka``, a franka_ros ``FrankaState`` (``O_T_EE``, ``O_F_ext_hat_K``),
the fingers in ``/joint_states``, ``world -> panda_link0`` on ``/tf_static``;
ROS 2 types in ``cdr`` (``--ros 2``) or ROS 1 types in ``ros1`` (``--ros 1``).
It takes published ``geometry_msgs/PoseStamped`` goals (the equilibrium pose
of a Cartesian impedance controller) and ``std_msgs/String`` actions
(``grasp``, ``release``), follows goals at a finite speed, closes on the
nearest object and carries it. A scripted teacher (:mod:`.hands`) pushes or
moves the arm. Being a Foxglove server, it can be watched in Foxglove itself.
"""

from __future__ import annotations

import threading
import time
from pathlib import Path
from typing import Any, Literal

import numpy as np

from ..geometry.transforms import (
    FloatArray,
    normalize_quaternions,
    transforms_from_pq,
)
from ..sim.tasks import HOME, TASKS
from .arm import Arm
from .hands import Hand
from .server import RobotServer
from .topics import FRANKA_TOPIC, Message, messages

GOAL_TOPIC = "/cartesian_impedance_example_controller/equilibrium_pose"
ACTION_TOPIC = "/lira/action"
#: How often (Hz) the FrankaState goes out: franka_state_controller's default ``publish_rate``.
FRANKA_RATE = 30.0
#: The gripper closes and opens at this speed (m/s).
FINGER_SPEED = 0.1
#: Pushing the arm 1 m away from its equilibrium takes this force (N/m): the controller's stiffness.
STIFFNESS = 500.0
#: How late (s) the real-time loop may fall before simulated time runs slower than the clock.
BEHIND = 0.1
#: The stamp (epoch seconds) of simulated time 0 of a robot stepped by ``run_for``.
START_STAMP = 1_767_225_600.0


class SimRobot:
    """The simulated robot and its server.

    Args:
        objects: Object frames (top centre) in the base frame.
        port: The server's port (0: any free one; see :attr:`address`).
        ros: 1 (ros1 encoding, ros1msg schemas) or 2 (cdr, ros2msg).
        franka: Also publish a franka_ros FrankaState on ``/franka_state_controller/franka_states``
            (at :data:`FRANKA_RATE`).
        teacher: Who pushes or moves the arm, if anyone.
        speed: How fast (m/s) the arm follows a goal.
        rate: Control and publishing rate (Hz).
        jitter: Motion-capture noise (m, standard deviation) on every published pose.
        force_noise: Noise (N, standard deviation) of the force estimate.
        force_bias: Bias (N, base frame) of the force estimate, as a force sensor's.
        load_weight: What a carried object adds to the force estimate (N, down), as an
            unmodelled load does on a real arm.
        realtime: Run the control loop on its own, in real time; without it the robot moves
            only when :meth:`run_for` steps it (simulated time, for tests).
        physics: The arm is the physical Panda (:mod:`.physics`, MuJoCo) under Cartesian
            impedance control: the teacher's hand is a force, a grasped box is held by
            friction, the force estimate is libfranka's (``force_noise`` its noise).
    """

    def __init__(
        self,
        objects: dict[str, FloatArray],
        *,
        port: int = 0,
        ros: Literal[1, 2] = 2,
        franka: bool = False,
        teacher: Hand | None = None,
        speed: float = 0.3,
        rate: float = 100.0,
        jitter: float = 0.0,
        force_noise: float = 0.0,
        force_bias: tuple[float, float, float] = (0.0, 0.0, 0.0),
        load_weight: float = 0.0,
        seed: int = 0,
        host: str = "127.0.0.1",
        realtime: bool = True,
        physics: bool = False,
    ) -> None:
        self.objects = {k: v.copy() for k, v in objects.items()}
        self.ros, self.franka, self.teacher = ros, franka, teacher
        self.speed, self.dt, self.jitter, self.force_noise = speed, 1.0 / rate, jitter, force_noise
        self.rng = np.random.default_rng(seed)
        self.load_weight = load_weight
        self.force_bias = np.asarray(force_bias, dtype=np.float64)
        self.arm = Arm()
        self._now = 0.0
        self.lock = threading.Lock()
        if teacher is not None:
            teacher.dt = self.dt
        self._held: FloatArray | None = None
        self.physical: Any = None
        if physics:
            from .physics.arm import PhysicalArm  # noqa: PLC0415 - mujoco only when asked for

            self.physical = PhysicalArm(
                self.objects, HOME, force_bias=self.force_bias, force_noise=force_noise, seed=seed
            )
            self.arm.ee, self.arm.width, self.objects, self.arm.force = self.physical.state(
                self.objects
            )
        self.server = RobotServer(ros, host, port, self._received)
        self.context, self.channels = self.server.context, self.server.channels
        self._address = f"ws://127.0.0.1:{self.server.port}"
        for name in self.objects:
            self.server.channel(f"/vrpn_mocap/{name}/pose", "geometry_msgs/PoseStamped")
        self.server.channel("/tf", "tf2_msgs/TFMessage")
        self.server.channel("/tf_static", "tf2_msgs/TFMessage")
        self.server.channel("/joint_states", "sensor_msgs/JointState")
        if franka:
            self.server.channel(FRANKA_TOPIC, "franka_msgs/FrankaState")
        #: The physical arm drawn for Foxglove (:mod:`.physics.scene`).
        self.scene = self.physical.scene(self.context, "panda_link0") if physics else None
        self._running = True
        #: Simulated seconds a wall-clock second, over the last second (real time: 1.0).
        self.realtime_factor = 1.0
        #: The lowest real-time factor of any second so far.
        self.slowest = 1.0
        self._ticks = 0
        self._franka_slot = -1
        self._clock = 0.0
        self._thread: threading.Thread | None = None
        if realtime:
            self._thread = threading.Thread(target=self._loop, name="sim robot", daemon=True)
            self._thread.start()

    @property
    def address(self) -> str:
        """``ws://127.0.0.1:PORT`` (also once the server is stopped)."""
        return self._address

    def publish(self, topic: str, fields: dict[str, Any]) -> None:
        """Publish one message (nested fields) on a topic of the robot."""
        self.server.publish(topic, fields)

    def _received(self, msg: Any) -> None:
        """A goal or an action from lira."""
        with self.lock:
            if hasattr(msg, "data"):
                self._act(str(msg.data))
            elif hasattr(msg, "pose"):
                p, o = msg.pose.position, msg.pose.orientation
                goal = _matrix((p.x, p.y, p.z), (o.x, o.y, o.z, o.w))
                self.arm.goal_messages += 1
                if self.arm.goal is None or not np.array_equal(goal, self.arm.goal):
                    self.arm.goals += 1  # the same equilibrium published again is no new goal
                    self.arm.goal_times.append(self._now)
                self.arm.goal = goal
                if self.physical is not None:
                    self.physical.goal(goal)

    def _act(self, action: str) -> None:
        self.arm.act(action, self.objects)
        if self.physical is not None:
            self.physical.act(action)

    # --- the control loop -------------------------------------------------------------

    def _loop(self) -> None:
        """Tick in real time; more than :data:`BEHIND` late, simulated time runs slower than the
        wall clock (said by :attr:`realtime_factor`) instead of catching up in a burst."""
        next_time = window = time.monotonic()
        ticks = 0
        while self._running:
            self._tick(time.monotonic(), time.time())
            ticks += 1
            now = time.monotonic()
            if now - window >= 1.0:
                self.realtime_factor = ticks * self.dt / (now - window)
                self.slowest = min(self.slowest, self.realtime_factor)
                window, ticks = now, 0
            next_time = max(next_time + self.dt, now - BEHIND)
            time.sleep(max(0.0, next_time - time.monotonic()))

    def _tick(self, now: float, stamp: float) -> None:
        """One control period: the arm and the hand move, then everything is published."""
        with self.lock:
            self._step(now)
            messages = self._messages(stamp, self._ticks)
        for topic, fields in messages:
            self.publish(topic, fields)
        if self.scene is not None:
            self.scene.log(stamp, self.arm.goal[:3, 3] if self.arm.goal is not None else None)
        self._ticks += 1

    def run_for(self, seconds: float) -> None:
        """Advance a robot made with ``realtime=False`` by ``seconds`` of simulated time."""
        if self._thread is not None:
            msg = "run_for steps a robot made with realtime=False; this one runs on its own"
            raise RuntimeError(msg)
        for _ in range(round(seconds / self.dt)):
            self._tick(self._clock, START_STAMP + self._clock)
            self._clock += self.dt

    def meant(self) -> FloatArray | None:
        """Where the teacher means the carried object to go (None: nothing carried)."""
        arm = self.arm
        if self.teacher is None or arm.carried is None:
            return None
        carried = self.objects[arm.carried] if self.physical else arm.ee @ arm.carried_in_ee
        return self.teacher.meant(arm.carried, self.objects, arm.ee[:3, 3] - carried[:3, 3])

    def _teacher_goal(self) -> FloatArray | None:
        """The goal the teacher judges: not where the arm grasped."""
        goal = self.arm.goal[:3, 3] if self.arm.goal is not None else None
        return None if goal is None or np.allclose(goal, self.arm.grasped_at) else goal

    def _physical_step(self, now: float) -> None:
        arm, physical = self.arm, self.physical
        if self.teacher is not None:
            touch = self.teacher.touch(
                now, self._teacher_goal(), arm.ee[:3, 3], physical.at_rest(), self.meant()
            )
            physical.touched(touch)
        physical.run(self.dt)
        arm.ee, arm.width, self.objects, arm.force = physical.state(self.objects)

    def _step(self, now: float) -> None:
        self._now = now
        if self.physical is not None:
            self._physical_step(now)
            return
        arm = self.arm
        at_rest = arm.follow(self.speed * self.dt)
        arm.ee = arm.equilibrium.copy()
        arm.force = np.zeros(3)
        if self.teacher is not None:
            touch = self.teacher.touch(
                now, self._teacher_goal(), arm.ee[:3, 3], at_rest, self.meant()
            )
            if touch.held_at is not None:
                arm.ee[:3, 3] = touch.held_at
                self._held = touch.held_at
            else:
                held = self._held
                if (
                    held is not None
                ):  # let go: the controller takes over from where the hand left it
                    arm.equilibrium[:3, 3] = held
                    arm.ee[:3, 3] = held
                    self._held = None
                arm.ee[:3, 3] += touch.offset
            arm.force = STIFFNESS * (arm.ee[:3, 3] - arm.equilibrium[:3, 3])
        if arm.carried is not None:
            self.objects[arm.carried] = arm.ee @ arm.carried_in_ee
            arm.force = arm.force + np.array([0.0, 0.0, -self.load_weight])
        arm.close(FINGER_SPEED * self.dt)

    def _noisy(self, transform: FloatArray) -> FloatArray:
        if not self.jitter:
            return transform
        out = transform.copy()
        out[:3, 3] += self.rng.normal(0.0, self.jitter, 3)
        return np.asarray(out, dtype=np.float64)

    def _messages(self, t: float, tick: int) -> list[Message]:
        objects = {name: self._noisy(transform) for name, transform in self.objects.items()}
        return messages(t, tick, self._noisy(self.arm.ee), objects, self.arm.width, self._state(t))

    def _state(self, t: float) -> dict[str, Any] | None:
        """The FrankaState's force and joints, if one is due at ``t`` (at :data:`FRANKA_RATE`)."""
        slot = int(t * FRANKA_RATE)
        if not self.franka or slot == self._franka_slot:
            return None
        self._franka_slot = slot
        force = self.arm.force
        if self.physical is None:  # the physical arm's estimate has its own bias and noise
            force = force + self.force_bias
            if self.force_noise:
                force = force + self.rng.normal(0.0, self.force_noise, 3)
        joints = self.physical.joints() if self.physical is not None else {}
        return {"O_F_ext_hat_K": [*map(float, force), 0.0, 0.0, 0.0], **joints}

    def stop(self) -> None:
        """Stop the loop and the server (a client sees the connection close)."""
        self._running = False
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        self.server.stop()

    def picture(self, path: Path) -> None:
        """The physical robot now, as a PNG (:mod:`.physics.picture`), its goals marked."""
        from .physics.picture import render  # noqa: PLC0415 - mujoco only when asked for

        goal = self.arm.goal[:3, 3] if self.arm.goal is not None else None
        render(self.physical.panda, path, goal, list(getattr(self.teacher, "_pushed", [])))


def _matrix(p: tuple[float, float, float], q: tuple[float, float, float, float]) -> FloatArray:
    unit, _ = normalize_quaternions(np.array(q, dtype=np.float64))
    return np.asarray(transforms_from_pq(np.array(p, dtype=np.float64), unit)[0], dtype=np.float64)


def stacking_intent() -> dict[str, str]:
    """What the stacking sample's teacher means: box 1 on box 2, 3 on 4, 5 on 6."""
    answer = TASKS["stacking"].answer
    return {answer[i][0]: answer[i + 1][0] for i in range(0, len(answer) - 1, 2)}


__all__ = [
    "ACTION_TOPIC",
    "FRANKA_RATE",
    "FRANKA_TOPIC",
    "GOAL_TOPIC",
    "SimRobot",
    "stacking_intent",
]
