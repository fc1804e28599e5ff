"""The ``rclpy`` backend: a proper ROS 2 node, for a robot with ROS 2 sourced.

rclpy is built for the distribution's system Python (Humble: 3.10, Jazzy: 3.12);
tauframe must run on that Python for the import to work (docs/ros2.md).

The node declares its topics and command settings as ROS parameters (the config
values are the defaults, so ``ros_args: [--ros-args, -p, image_topic:=/cam]`` or
``ros2 param get /tauframe image_topic`` work as on any node) and spins a
single-threaded executor in a background thread; callbacks only queue messages,
which the platform takes from the main thread.

rclpy cannot be installed on the development machines, so tests run this module
against tests/fake_rclpy.py, a test double of the few rclpy calls used here.
"""

from __future__ import annotations

import collections
import importlib
import threading
from typing import Any

from tauframe.ros.convert import (
    ImuSample,
    JointSample,
    OdomSample,
    RawImage,
    imu_of,
    joint_of,
    odom_of,
    raw_image_of,
    s_to_stamp,
)
from tauframe.ros.settings import QosSettings

from .config import JackalConfig


def _import(name: str) -> Any:
    return importlib.import_module(name)


class RclpyBackend:
    def __init__(self, config: JackalConfig) -> None:
        self.config = config
        self.dropped = 0
        self.parameters: dict[str, Any] = {}
        self._cond = threading.Condition()
        self._image: Any = None
        self._odom: collections.deque[Any] = collections.deque(maxlen=config.qos.state.depth)
        self._imu: collections.deque[Any] = collections.deque(maxlen=config.qos.state.depth)
        self._lock = threading.Lock()
        self._publisher: Any = None
        self._node: Any = None
        self._executor: Any = None
        self._context: Any = None
        self._thread: threading.Thread | None = None
        self._stamped = config.cmd_type == "twist_stamped"
        self._twist_type: Any = None
        self._joints: collections.deque[Any] = collections.deque(maxlen=config.qos.state.depth)
        self._pan_publisher: Any = None
        self._float64: Any = None

    # --- ROS plumbing ------------------------------------------------------------

    def _qos(self, settings: QosSettings) -> Any:
        q = _import("rclpy.qos")
        reliability = (
            q.ReliabilityPolicy.RELIABLE
            if settings.reliability == "reliable"
            else q.ReliabilityPolicy.BEST_EFFORT
        )
        return q.QoSProfile(
            depth=settings.depth,
            reliability=reliability,
            history=q.HistoryPolicy.KEEP_LAST,
            durability=q.DurabilityPolicy.VOLATILE,
        )

    def _declare(self, node: Any) -> dict[str, Any]:
        """Config values become parameter defaults; the node's values win."""
        c = self.config
        defaults = {
            "image_topic": c.topics.image,
            "image_format": c.topics.image_format,
            "odometry_topic": c.topics.odometry or "",
            "imu_topic": c.topics.imu or "",
            "cmd_vel_topic": c.topics.cmd_vel,
            "cmd_type": c.cmd_type,
            "cmd_frame_id": c.frames.base,
        }
        return {k: node.declare_parameter(k, v).value for k, v in defaults.items()}

    def open(self) -> None:
        rclpy = _import("rclpy")
        executors = _import("rclpy.executors")
        node_mod = _import("rclpy.node")
        sensor = _import("sensor_msgs.msg")
        nav = _import("nav_msgs.msg")
        geometry = _import("geometry_msgs.msg")
        c = self.config
        self._context = rclpy.Context()
        rclpy.init(args=list(c.ros_args) or None, context=self._context, domain_id=c.domain_id)
        node = node_mod.Node(c.node_name, context=self._context)
        self._node = node
        p = self.parameters = self._declare(node)
        compressed = p["image_format"] == "compressed"
        image_type = sensor.CompressedImage if compressed else sensor.Image
        node.create_subscription(
            image_type, p["image_topic"], self._on_image, self._qos(c.qos.image)
        )
        if p["odometry_topic"]:
            node.create_subscription(
                nav.Odometry, p["odometry_topic"], self._odom.append, self._qos(c.qos.state)
            )
        if p["imu_topic"]:
            node.create_subscription(
                sensor.Imu, p["imu_topic"], self._imu.append, self._qos(c.qos.state)
            )
        self._stamped = p["cmd_type"] == "twist_stamped"
        self._twist_type = geometry.TwistStamped if self._stamped else geometry.Twist
        self._publisher = node.create_publisher(
            self._twist_type, p["cmd_vel_topic"], self._qos(c.qos.cmd_vel)
        )
        if c.topics.joint_states is not None:
            node.create_subscription(
                sensor.JointState,
                c.topics.joint_states,
                self._joints.append,
                self._qos(c.qos.state),
            )
        if c.topics.pan_command is not None:
            self._float64 = _import("std_msgs.msg").Float64
            self._pan_publisher = node.create_publisher(
                self._float64, c.topics.pan_command, self._qos(c.qos.cmd_vel)
            )
        self._executor = executors.SingleThreadedExecutor(context=self._context)
        self._executor.add_node(node)
        self._thread = threading.Thread(target=self._spin, name="tauframe-rclpy", daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        try:
            self._executor.spin()
        except Exception:  # shutdown while spinning ends the thread, nothing else
            if self._context is not None and self._context.ok():
                raise

    def close(self) -> None:
        rclpy = _import("rclpy")
        with self._lock:
            self._publisher = None
            self._pan_publisher = None
        if self._executor is not None:
            self._executor.shutdown()
        if self._node is not None:
            self._node.destroy_node()
        if self._context is not None and self._context.ok():
            rclpy.shutdown(context=self._context)
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        self._executor = self._node = self._thread = None

    # --- callbacks (executor thread) ---------------------------------------------

    def _on_image(self, msg: Any) -> None:
        with self._cond:
            if self._image is not None:
                self.dropped += 1
            self._image = msg
            self._cond.notify_all()

    # --- the Backend protocol ------------------------------------------------------

    def wait_image(self, timeout_s: float) -> RawImage | None:
        with self._cond:
            if self._image is None:
                self._cond.wait(timeout_s)
            msg, self._image = self._image, None
        if msg is None:
            return None
        return raw_image_of(msg, self.parameters.get("image_format") == "compressed")

    def take_odometry(self) -> list[OdomSample]:
        out = []
        while self._odom:
            out.append(odom_of(self._odom.popleft()))
        return out

    def take_imu(self) -> list[ImuSample]:
        out = []
        while self._imu:
            out.append(imu_of(self._imu.popleft()))
        return out

    def take_joints(self) -> list[JointSample]:
        out = []
        while self._joints:
            j = joint_of(self._joints.popleft(), self.config.pan_joint)
            if j is not None:
                out.append(j)
        return out

    def publish_pan(self, angle: float) -> None:
        if self._float64 is None:
            return
        msg = self._float64()
        msg.data = float(angle)
        with self._lock:
            if self._pan_publisher is not None:
                self._pan_publisher.publish(msg)

    def publish(self, v: float, u: float, stamp_s: float) -> None:
        if self._twist_type is None:
            return
        msg = self._twist_type()
        twist = msg.twist if self._stamped else msg
        twist.linear.x = float(v)
        twist.angular.z = float(u)
        if self._stamped:
            msg.header.stamp.sec, msg.header.stamp.nanosec = s_to_stamp(stamp_s)
            msg.header.frame_id = self.parameters.get("cmd_frame_id", self.config.frames.base)
        with self._lock:
            if self._publisher is not None:
                self._publisher.publish(msg)

    def flush(self, timeout_s: float) -> None:
        with self._lock:
            publisher = self._publisher
        if publisher is not None:
            duration = _import("rclpy.duration").Duration
            publisher.wait_for_all_acked(duration(nanoseconds=int(timeout_s * 1e9)))

    def describe(self) -> dict[str, Any]:
        return {"backend": "rclpy", "node": self.config.node_name, "parameters": self.parameters}
