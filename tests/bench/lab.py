"""A franka lab on a real ROS 1 graph, for the bench tests: run with Debian's python3 and rospy
(not lira's environment: nothing of lira is imported).

``python3 lab.py SETUP.json`` publishes what a lab publishes: motion-capture
``geometry_msgs/PoseStamped`` of every box on ``/vrpn_mocap/NAME/pose`` in
``world`` (100 Hz), ``world -> panda_link0`` on a latched ``/tf_static``, the
end-effector on ``/tf`` (``panda_link0 -> panda_hand_tcp``, 100 Hz, unless
``"tf": false``) and as a ``franka_msgs/FrankaState`` where franka_msgs is
built, the fingers on ``/joint_states``. A small arm follows the equilibrium
pose it receives on the goal topic at 0.3 m/s; ``grasp`` and ``release`` on
the action topic close and open the fingers (a grasp carries the nearest box
within 4 cm). It prints one JSON line per goal message received
(``{"goal": [x, y, z]}``) and per action, and ``{"ready": true}`` once
everything is advertised. ``"late": {"TOPIC": SECONDS}`` starts publishing a
box's topic only that long after the start.
"""

import json
import sys
import threading
import time

import numpy as np
import rospy
from geometry_msgs.msg import PoseStamped, TransformStamped
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage

try:
    from franka_msgs.msg import FrankaState
except ImportError:
    FrankaState = None

SPEED = 0.3
RATE = 100.0
OPEN, CLOSED = 0.08, 0.05


def quaternion(m):
    """xyzw of a rotation matrix."""
    w = np.sqrt(max(1e-12, 1.0 + m[0, 0] + m[1, 1] + m[2, 2])) / 2.0
    x = (m[2, 1] - m[1, 2]) / (4.0 * w)
    y = (m[0, 2] - m[2, 0]) / (4.0 * w)
    z = (m[1, 0] - m[0, 1]) / (4.0 * w)
    return x, y, z, w


def matrix(p, q):
    x, y, z, w = q
    n = np.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    m = np.eye(4)
    m[:3, :3] = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]
    m[:3, 3] = p
    return m


def say(**fields):
    print(json.dumps(fields), flush=True)


class Lab:
    def __init__(self, setup):
        self.base_in_world = np.array(setup["base_in_world"])
        self.objects = {k: np.array(v) for k, v in setup["objects"].items()}
        self.ee = np.array(setup["home"])
        self.equilibrium = self.ee.copy()
        self.goal = None
        self.width, self.target_width = OPEN, OPEN
        self.carried, self.carried_in_ee = None, None
        self.lock = threading.Lock()
        self.started = time.monotonic()
        self.late = setup.get("late", {})
        self.tf = setup.get("tf", True)
        self.mocap = {}
        for name in self.objects:
            topic = f"/vrpn_mocap/{name}/pose"
            if topic not in self.late:
                self.mocap[name] = rospy.Publisher(topic, PoseStamped, queue_size=10)
        static = rospy.Publisher("/tf_static", TFMessage, queue_size=1, latch=True)
        self.tf_pub = rospy.Publisher("/tf", TFMessage, queue_size=10) if self.tf else None
        self.joints = rospy.Publisher("/joint_states", JointState, queue_size=10)
        self.state = None
        if FrankaState is not None:
            topic = "/franka_state_controller/franka_states"
            self.state = rospy.Publisher(topic, FrankaState, queue_size=10)
        rospy.Subscriber(setup["goal_topic"], PoseStamped, self.on_goal)
        rospy.Subscriber(setup["action_topic"], String, self.on_action)
        static.publish(TFMessage([self.transform("world", "panda_link0", self.base_in_world)]))

    def transform(self, parent, child, m):
        t = TransformStamped()
        t.header.stamp = rospy.Time.now()
        t.header.frame_id = parent
        t.child_frame_id = child
        t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = m[:3, 3]
        r = t.transform.rotation
        r.x, r.y, r.z, r.w = quaternion(m)
        return t

    def on_goal(self, msg):
        p, o = msg.pose.position, msg.pose.orientation
        with self.lock:
            self.goal = matrix((p.x, p.y, p.z), (o.x, o.y, o.z, o.w))
        say(goal=[p.x, p.y, p.z])

    def on_action(self, msg):
        with self.lock:
            if msg.data == "grasp":
                name = min(
                    self.objects,
                    key=lambda n: np.linalg.norm(self.objects[n][:3, 3] - self.ee[:3, 3]),
                )
                if np.linalg.norm(self.objects[name][:3, 3] - self.ee[:3, 3]) < 0.04:
                    self.carried = name
                    self.carried_in_ee = np.linalg.inv(self.ee) @ self.objects[name]
                self.target_width = CLOSED
            elif msg.data == "release":
                self.carried = None
                self.target_width = OPEN
        say(action=msg.data)

    def step(self, dt):
        with self.lock:
            if self.goal is not None:
                step = self.goal[:3, 3] - self.equilibrium[:3, 3]
                distance = np.linalg.norm(step)
                self.equilibrium[:3, :3] = self.goal[:3, :3]
                if distance > 1e-12:
                    self.equilibrium[:3, 3] += step * min(1.0, SPEED * dt / distance)
            self.ee = self.equilibrium.copy()
            if self.carried is not None:
                self.objects[self.carried] = self.ee @ self.carried_in_ee
            change = self.target_width - self.width
            self.width += float(np.clip(change, -0.1 * dt, 0.1 * dt))

    def publish(self):
        now = rospy.Time.now()
        for name, m in self.objects.items():
            topic = f"/vrpn_mocap/{name}/pose"
            if name not in self.mocap and time.monotonic() - self.started >= self.late[topic]:
                self.mocap[name] = rospy.Publisher(topic, PoseStamped, queue_size=10)
            if name not in self.mocap:
                continue
            msg = PoseStamped()
            msg.header.stamp, msg.header.frame_id = now, "world"
            w = self.base_in_world @ m
            msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = w[:3, 3]
            o = msg.pose.orientation
            o.x, o.y, o.z, o.w = quaternion(w)
            self.mocap[name].publish(msg)
        if self.tf_pub is not None:
            self.tf_pub.publish(
                TFMessage([self.transform("panda_link0", "panda_hand_tcp", self.ee)])
            )
        joints = JointState()
        joints.header.stamp = now
        joints.name = ["panda_finger_joint1", "panda_finger_joint2"]
        joints.position = [self.width / 2] * 2
        self.joints.publish(joints)
        if self.state is not None:
            state = FrankaState()
            state.header.stamp = now
            state.O_T_EE = self.ee.T.reshape(-1).tolist()
            state.O_T_EE_d = state.O_T_EE
            state.robot_mode = 2
            self.state.publish(state)


def main():
    with open(sys.argv[1]) as f:
        setup = json.load(f)
    rospy.init_node("lab", anonymous=True, disable_signals=True)
    lab = Lab(setup)
    say(ready=True)
    rate = rospy.Rate(RATE)
    while not rospy.is_shutdown():
        lab.step(1.0 / RATE)
        lab.publish()
        rate.sleep()


if __name__ == "__main__":
    main()
