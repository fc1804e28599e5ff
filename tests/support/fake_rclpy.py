"""FakeRclpy: a test double, not rclpy.

rclpy only exists inside a sourced ROS 2 install, which these machines cannot
have. This module stands in for the handful of rclpy calls the jackal platform's
``rclpy`` backend makes (init/shutdown with a context, a Node with parameters,
subscriptions, publishers, a single-threaded executor, QoS profiles) and for the
generated message classes it uses, with the same attribute names and default
construction as rosidl's Python messages. It records what the backend asked for so
tests can check topics, QoS, parameters and the shutdown sequence; it delivers
messages to callbacks from its own executor thread, as rclpy does.

It cannot show that the backend works with the real rclpy: the robot checklist in
docs/ros2.md covers that.
"""

from __future__ import annotations

import array
import queue
import sys
import types
from dataclasses import dataclass, field
from enum import Enum
from typing import Any


class ReliabilityPolicy(Enum):
    RELIABLE = 1
    BEST_EFFORT = 2


class HistoryPolicy(Enum):
    KEEP_LAST = 1
    KEEP_ALL = 2


class DurabilityPolicy(Enum):
    TRANSIENT_LOCAL = 1
    VOLATILE = 2


@dataclass
class QoSProfile:
    depth: int
    reliability: ReliabilityPolicy = ReliabilityPolicy.RELIABLE
    history: HistoryPolicy = HistoryPolicy.KEEP_LAST
    durability: DurabilityPolicy = DurabilityPolicy.VOLATILE


@dataclass
class Duration:
    nanoseconds: int = 0


# --- messages: default-constructible, nested, as rosidl generates them -------------


@dataclass
class Time:
    sec: int = 0
    nanosec: int = 0


@dataclass
class Header:
    stamp: Time = field(default_factory=Time)
    frame_id: str = ""


@dataclass
class Vector3:
    x: float = 0.0
    y: float = 0.0
    z: float = 0.0


@dataclass
class Quaternion:
    x: float = 0.0
    y: float = 0.0
    z: float = 0.0
    w: float = 1.0


@dataclass
class Point:
    x: float = 0.0
    y: float = 0.0
    z: float = 0.0


@dataclass
class Pose:
    position: Point = field(default_factory=Point)
    orientation: Quaternion = field(default_factory=Quaternion)


@dataclass
class PoseWithCovariance:
    pose: Pose = field(default_factory=Pose)


@dataclass
class Twist:
    linear: Vector3 = field(default_factory=Vector3)
    angular: Vector3 = field(default_factory=Vector3)


@dataclass
class TwistWithCovariance:
    twist: Twist = field(default_factory=Twist)


@dataclass
class TwistStamped:
    header: Header = field(default_factory=Header)
    twist: Twist = field(default_factory=Twist)


@dataclass
class Odometry:
    header: Header = field(default_factory=Header)
    child_frame_id: str = ""
    pose: PoseWithCovariance = field(default_factory=PoseWithCovariance)
    twist: TwistWithCovariance = field(default_factory=TwistWithCovariance)


@dataclass
class Imu:
    header: Header = field(default_factory=Header)
    angular_velocity: Vector3 = field(default_factory=Vector3)


@dataclass
class JointState:
    header: Header = field(default_factory=Header)
    name: list[str] = field(default_factory=list)
    position: list[float] = field(default_factory=list)
    velocity: list[float] = field(default_factory=list)
    effort: list[float] = field(default_factory=list)


@dataclass
class Float64:
    data: float = 0.0


@dataclass
class Image:
    header: Header = field(default_factory=Header)
    height: int = 0
    width: int = 0
    encoding: str = ""
    is_bigendian: int = 0
    step: int = 0
    data: array.array[int] = field(default_factory=lambda: array.array("B"))


@dataclass
class CompressedImage:
    header: Header = field(default_factory=Header)
    format: str = ""
    data: array.array[int] = field(default_factory=lambda: array.array("B"))


# --- rclpy ---------------------------------------------------------------------------


class FakeRclpyWorld:
    """Everything the double saw, plus ``deliver`` to play a publisher on a topic."""

    def __init__(self, parameter_overrides: dict[str, Any] | None = None) -> None:
        self.parameter_overrides = dict(parameter_overrides or {})
        self.init_calls: list[dict[str, Any]] = []
        self.shutdown_calls = 0
        self.nodes: list[FakeNode] = []
        self.inbox: queue.Queue[tuple[str, Any]] = queue.Queue()
        self.executors: list[FakeExecutor] = []

    @property
    def node(self) -> FakeNode:
        return self.nodes[-1]

    def deliver(self, topic: str, msg: Any) -> None:
        self.inbox.put((topic, msg))


class FakeContext:
    def __init__(self) -> None:
        self._ok = False

    def ok(self) -> bool:
        return self._ok


@dataclass
class FakeParameter:
    name: str
    value: Any


@dataclass
class FakeSubscription:
    msg_type: type
    topic: str
    callback: Any
    qos: QoSProfile


class FakePublisher:
    def __init__(self, msg_type: type, topic: str, qos: QoSProfile) -> None:
        self.msg_type, self.topic, self.qos = msg_type, topic, qos
        self.published: list[Any] = []
        self.acked_waits: list[Duration] = []

    def publish(self, msg: Any) -> None:
        assert isinstance(msg, self.msg_type), f"{type(msg)} on a {self.msg_type} publisher"
        self.published.append(msg)

    def wait_for_all_acked(self, timeout: Duration) -> bool:
        self.acked_waits.append(timeout)
        return True


class FakeNode:
    def __init__(self, world: FakeRclpyWorld, name: str, context: FakeContext) -> None:
        assert context.ok(), "Node created before rclpy.init"
        self.world, self.name, self.context = world, name, context
        self.parameters: dict[str, FakeParameter] = {}
        self.subscriptions: list[FakeSubscription] = []
        self.publishers: list[FakePublisher] = []
        self.destroyed = False

    def declare_parameter(self, name: str, value: Any) -> FakeParameter:
        param = FakeParameter(name, self.world.parameter_overrides.get(name, value))
        self.parameters[name] = param
        return param

    def create_subscription(self, msg_type: type, topic: str, cb: Any, qos: QoSProfile) -> Any:
        self.subscriptions.append(FakeSubscription(msg_type, topic, cb, qos))
        return self.subscriptions[-1]

    def create_publisher(self, msg_type: type, topic: str, qos: QoSProfile) -> FakePublisher:
        self.publishers.append(FakePublisher(msg_type, topic, qos))
        return self.publishers[-1]

    def destroy_node(self) -> None:
        self.destroyed = True


class FakeExecutor:
    def __init__(self, world: FakeRclpyWorld, context: FakeContext) -> None:
        self.world, self.context = world, context
        self.nodes: list[FakeNode] = []
        self.is_shutdown = False
        self.spinning = False
        world.executors.append(self)

    def add_node(self, node: FakeNode) -> None:
        self.nodes.append(node)

    def spin(self) -> None:
        self.spinning = True
        while not self.is_shutdown:
            try:
                topic, msg = self.world.inbox.get(timeout=0.01)
            except queue.Empty:
                continue
            for node in self.nodes:
                for sub in node.subscriptions:
                    if sub.topic == topic:
                        assert isinstance(msg, sub.msg_type), f"{type(msg)} on {topic}"
                        sub.callback(msg)
        self.spinning = False

    def shutdown(self, timeout_sec: float | None = None) -> bool:
        self.is_shutdown = True
        return True


def install(monkeypatch: Any, world: FakeRclpyWorld) -> None:
    """Put the double into sys.modules under rclpy's and the message packages' names."""

    def init(args: Any = None, *, context: FakeContext, domain_id: int | None = None) -> None:
        world.init_calls.append({"args": args, "domain_id": domain_id})
        context._ok = True

    def shutdown(*, context: FakeContext) -> None:
        world.shutdown_calls += 1
        context._ok = False

    def node_factory(name: str, *, context: FakeContext) -> FakeNode:
        world.nodes.append(FakeNode(world, name, context))
        return world.nodes[-1]

    def module(name: str, **attrs: Any) -> types.ModuleType:
        mod = types.ModuleType(name, "FakeRclpy test double, not rclpy")
        for key, value in attrs.items():
            setattr(mod, key, value)
        monkeypatch.setitem(sys.modules, name, mod)
        return mod

    module("rclpy", init=init, shutdown=shutdown, Context=FakeContext)
    module("rclpy.node", Node=node_factory)
    module("rclpy.executors", SingleThreadedExecutor=lambda context: FakeExecutor(world, context))
    module(
        "rclpy.qos",
        QoSProfile=QoSProfile,
        ReliabilityPolicy=ReliabilityPolicy,
        HistoryPolicy=HistoryPolicy,
        DurabilityPolicy=DurabilityPolicy,
    )
    module("rclpy.duration", Duration=Duration)
    for pkg in ("sensor_msgs", "nav_msgs", "geometry_msgs", "std_msgs"):
        module(pkg)
    module(
        "sensor_msgs.msg",
        Image=Image,
        CompressedImage=CompressedImage,
        Imu=Imu,
        JointState=JointState,
    )
    module("std_msgs.msg", Float64=Float64)
    module("nav_msgs.msg", Odometry=Odometry)
    module("geometry_msgs.msg", Twist=Twist, TwistStamped=TwistStamped, Vector3=Vector3)
