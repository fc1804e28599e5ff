"""The jackal platform's rclpy backend, run against FakeRclpy (a test double, not rclpy).

What can be checked without ROS: that the backend asks rclpy for the right things
(domain, node, parameters, topics, QoS, message types), feeds frames from executor
callbacks, publishes the commands, and shuts down in order with a final stop.
"""

from __future__ import annotations

import array
import time
from typing import Any

import numpy as np
import pytest
from support.fake_rclpy import FakeRclpyWorld, install
from tauframe.plugins.platforms.jackal.config import JackalConfig
from tauframe.plugins.platforms.jackal.platform import JackalPlatform

from tauframe.core.types import Command

IMAGE = np.arange(12 * 16, dtype=np.uint8).reshape(12, 16)


def ros_image(fake: Any, t_sec: int) -> Any:
    msg = fake.Image()
    msg.header.stamp.sec = t_sec
    msg.height, msg.width, msg.step, msg.encoding = 12, 16, 16, "mono8"
    msg.data = array.array("B", IMAGE.tobytes())
    return msg


def make(monkeypatch: Any, overrides: dict[str, Any] | None = None, **cfg: Any) -> Any:
    world = FakeRclpyWorld(overrides)
    install(monkeypatch, world)
    config = JackalConfig.model_validate(
        {"backend": "rclpy", "domain_id": 17, "node_name": "tau_nav", "watchdog_s": 5.0, **cfg}
    )
    return world, JackalPlatform(config)


def test_rclpy_node_parameters_topics_and_qos(monkeypatch: Any) -> None:
    world, platform = make(
        monkeypatch,
        {"image_topic": "/front/image_raw"},  # as `--ros-args -p image_topic:=...` would
        topics={"imu": "/imu/data", "cmd_vel": "/jackal_velocity_controller/cmd_vel"},
    )
    from support import fake_rclpy as fake

    with platform:
        node = world.node
        assert world.init_calls == [{"args": None, "domain_id": 17}]
        assert node.name == "tau_nav"
        assert node.parameters["image_topic"].value == "/front/image_raw"
        assert node.parameters["cmd_vel_topic"].value == "/jackal_velocity_controller/cmd_vel"
        subs = {s.topic: s for s in node.subscriptions}
        assert sorted(subs) == ["/front/image_raw", "/imu/data"]
        cam = subs["/front/image_raw"]
        assert cam.msg_type is fake.Image
        assert (cam.qos.reliability, cam.qos.depth) == (fake.ReliabilityPolicy.BEST_EFFORT, 1)
        (pub,) = node.publishers
        assert pub.topic == "/jackal_velocity_controller/cmd_vel" and pub.msg_type is fake.Twist
        assert (pub.qos.reliability, pub.qos.depth) == (fake.ReliabilityPolicy.RELIABLE, 10)
        assert world.executors[0].nodes == [node]


def test_rclpy_frames_commands_and_shutdown(monkeypatch: Any) -> None:
    world, platform = make(monkeypatch, topics={"imu": "/imu"}, cmd_type="twist_stamped")
    from support import fake_rclpy as fake

    with platform:
        frames = platform.frames()
        imu = fake.Imu()
        imu.angular_velocity.z = 0.5
        world.deliver("/imu", imu)
        time.sleep(0.05)
        world.deliver("/camera/image_raw", ros_image(fake, 7))
        frame = next(frames)
        platform.apply(Command(0.3, -0.2))
        executor = world.executors[0]
        assert executor.spinning
    assert frame.t == 7.0 and np.array_equal(frame.image, IMAGE)
    assert frame.omega == pytest.approx([0.0, -0.5, 0.0])
    (pub,) = world.node.publishers
    sent = [(m.twist.linear.x, m.twist.angular.z, m.header.frame_id) for m in pub.published]
    assert sent == [(0.3, -0.2, "base_link"), (0.0, 0.0, "base_link")]  # the last: on exit
    assert pub.acked_waits, "the final stop is flushed before the node goes"
    assert executor.is_shutdown and not executor.spinning
    assert world.node.destroyed and world.shutdown_calls == 1


def test_rclpy_newest_image_wins_and_drops_are_counted(monkeypatch: Any) -> None:
    world, platform = make(monkeypatch)
    from support import fake_rclpy as fake

    with platform:
        for sec in (1, 2, 3):
            world.deliver("/camera/image_raw", ros_image(fake, sec))
        deadline = time.monotonic() + 2
        while not world.inbox.empty() and time.monotonic() < deadline:
            time.sleep(0.01)
        time.sleep(0.05)
        frame = next(platform.frames())
    assert frame.t == 3.0
    assert platform.metrics()["images_dropped"] == 2


def test_rclpy_pan_joint_command_and_state(monkeypatch: Any) -> None:
    """The pan joint through the rclpy backend: JointState in (the named joint, its
    rate from successive positions without a velocity), Float64 position out, and the
    camera-frame omega with the pan rate added to the IMU's."""
    world, platform = make(
        monkeypatch,
        topics={"imu": "/imu", "pan_command": "/ptu/pan", "joint_states": "/joint_states"},
    )
    from support import fake_rclpy as fake

    from tauframe.core.types import CameraAim

    assert platform.pan_joint
    with platform:
        frames = platform.frames()
        got = []
        for k, pan in enumerate([0.0, -0.05]):
            js = fake.JointState(name=["tilt", "camera_pan"], position=[0.3, pan])
            js.header.stamp.sec = k
            imu = fake.Imu()
            imu.angular_velocity.z = 0.05
            world.deliver("/joint_states", js)
            world.deliver("/imu", imu)
            time.sleep(0.05)
            world.deliver("/camera/image_raw", ros_image(fake, 7 + k))
            got.append(next(frames))
            platform.aim(CameraAim(-0.05, pan - 0.05))
    assert got[1].motion is not None
    assert got[1].motion.pan == pytest.approx(-0.05)
    assert got[1].motion.pan_rate == pytest.approx(-0.05)  # 0.05 rad over 1 s
    assert got[1].omega is not None and abs(got[1].omega[1]) < 1e-9  # body + pan = 0
    pubs = {p.topic: p for p in world.node.publishers}
    assert [m.data for m in pubs["/ptu/pan"].published] == pytest.approx([-0.05, -0.1])
    assert pubs["/ptu/pan"].msg_type is fake.Float64
