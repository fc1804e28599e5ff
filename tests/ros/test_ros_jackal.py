"""The jackal platform over its dds backend, against a robot made of DDS endpoints.

The "robot" here is a second Cyclone participant in this process on a test-specific
domain, restricted to loopback: it publishes camera, IMU and odometry samples and
reads what the platform commands, so each test checks what a ROS 2 base would get.
"""

from __future__ import annotations

import subprocess
import sys
import time
from collections.abc import Iterator
from typing import Any

import cv2
import numpy as np
import pytest

pytest.importorskip("cyclonedds")

from support.ros import LOOPBACK, ROOT, domain_id, unique_topic
from tauframe.plugins.platforms.jackal.config import JackalConfig
from tauframe.plugins.platforms.jackal.platform import JackalPlatform
from tauframe.plugins.platforms.jackal.watchdog import Watchdog

from tauframe.core.types import Command
from tauframe.errors import DataError, UserError
from tauframe.ros import dds, msgs
from tauframe.ros.settings import DdsSettings, QosSettings

RELIABLE = QosSettings(reliability="reliable", depth=50)
IMAGE = np.random.default_rng(5).integers(0, 256, (48, 64), dtype=np.uint8)


class Robot:
    """The other end of the wire: what a ROS 2 Jackal driver stack would be."""

    def __init__(self, config: JackalConfig) -> None:
        t = config.topics
        self.session = dds.Session(config.domain_id, DdsSettings.model_validate(LOOPBACK))
        compressed = t.image_format == "compressed"
        self.camera = self.session.writer(
            t.image, msgs.CompressedImage if compressed else msgs.Image, RELIABLE
        )
        self.imu = self.session.writer(t.imu or unique_topic("imu"), msgs.Imu, RELIABLE)
        self.odom = self.session.writer(t.odometry or unique_topic("odom"), msgs.Odometry, RELIABLE)
        stamped = config.cmd_type == "twist_stamped"
        self.cmd = self.session.reader(
            t.cmd_vel, msgs.TwistStamped if stamped else msgs.Twist, RELIABLE
        )
        self.received: list[Any] = []

    def wait_matched(self) -> None:
        assert dds.wait_matched(self.camera.get_matched_subscriptions, 5)
        assert dds.wait_matched(self.cmd.matched, 5)

    def image(self, t: float, data: Any = IMAGE, encoding: str = "mono8") -> None:
        sec, ns = divmod(round(t * 1e9), 1_000_000_000)
        h, w = data.shape[:2]
        self.camera.write(
            msgs.Image(msgs.Header(msgs.Time(sec, ns), "cam"), h, w, encoding, 0, w, data)
        )

    def commands(self, n: int, timeout_s: float = 3.0) -> list[Any]:
        deadline = time.monotonic() + timeout_s
        while len(self.received) < n and time.monotonic() < deadline:
            self.cmd.wait(0.05)
            self.received += self.cmd.take()
        return self.received

    def close(self) -> None:
        self.session.close()


def config(**overrides: Any) -> JackalConfig:
    topics = {"image": unique_topic("image"), "cmd_vel": unique_topic("cmd_vel")}
    topics.update(overrides.pop("topics", {}))
    base = {"domain_id": domain_id(), "dds": LOOPBACK, "topics": topics, "watchdog_s": 5.0}
    return JackalConfig.model_validate({**base, **overrides})


@pytest.fixture
def robot_for() -> Iterator[Any]:
    robots: list[Robot] = []

    def make(cfg: JackalConfig) -> Robot:
        robots.append(Robot(cfg))
        return robots[-1]

    yield make
    for r in robots:
        r.close()


def test_jackal_frames_carry_imu_omega_in_camera_frame(robot_for: Any) -> None:
    cfg = config(topics={"imu": unique_topic("imu"), "odometry": unique_topic("odom")})
    robot = robot_for(cfg)
    with JackalPlatform(cfg) as platform:
        robot.wait_matched()
        frames = platform.frames()
        seen = []
        for k in range(3):
            for wz in (0.2, 0.4):  # two IMU samples per frame interval: their mean is used
                robot.imu.write(msgs.Imu(angular_velocity=msgs.Vector3(0.0, 0.0, wz * (k + 1))))
            robot.odom.write(
                msgs.Odometry(
                    pose=msgs.PoseWithCovariance(
                        msgs.Pose(msgs.Point(1.0 + k, 2.0, 0.0), msgs.Quaternion(0, 0, 0, 1))
                    )
                )
            )
            time.sleep(0.05)  # state first, then the image: as a driver at a higher rate
            robot.image(10.0 + 0.1 * k)
            seen.append(next(frames))
    assert [f.index for f in seen] == [0, 1, 2]
    assert [f.t for f in seen] == pytest.approx([10.0, 10.1, 10.2])
    assert np.array_equal(seen[0].image, IMAGE)
    for k, f in enumerate(seen):
        assert f.omega == pytest.approx([0.0, -0.3 * (k + 1), 0.0])
        assert f.truth is not None and (f.truth.x, f.truth.y) == pytest.approx((1.0 + k, 2.0))
    assert platform.metrics()["odometry_distance_m"] == pytest.approx(2.0)


def test_jackal_publishes_clamped_twist_stamped_with_image_stamp(robot_for: Any) -> None:
    cfg = config(cmd_type="twist_stamped", cmd_stamp="image", max_v=0.5)
    robot = robot_for(cfg)
    with JackalPlatform(cfg) as platform:
        robot.wait_matched()
        frames = platform.frames()
        robot.image(42.25)
        next(frames)
        platform.apply(Command(2.0, -0.3, "balance", "sense"))
        got = robot.commands(1)
    cmd = got[0]
    assert (cmd.twist.linear.x, cmd.twist.angular.z) == pytest.approx((0.5, -0.3))
    assert (cmd.header.stamp.sec, cmd.header.stamp.nanosec) == (42, 250_000_000)
    assert cmd.header.frame_id == "base_link"


def test_jackal_watchdog_stops_the_robot_when_frames_stop(robot_for: Any) -> None:
    cfg = config(watchdog_s=0.2)
    robot = robot_for(cfg)
    with JackalPlatform(cfg) as platform:
        robot.wait_matched()
        frames = platform.frames()
        robot.image(1.0)
        next(frames)
        platform.apply(Command(0.4, 0.1))
        got = robot.commands(2, timeout_s=2.0)
        assert platform.watchdog.stops >= 1
    speeds = [c.linear.x for c in got]
    assert speeds[0] == pytest.approx(0.4) and speeds[1] == 0.0


def test_jackal_exit_on_ctrl_c_publishes_zero(robot_for: Any) -> None:
    cfg = config()
    robot = robot_for(cfg)
    with pytest.raises(KeyboardInterrupt), JackalPlatform(cfg) as platform:
        robot.wait_matched()
        frames = platform.frames()
        robot.image(1.0)
        next(frames)
        platform.apply(Command(0.4, 0.2))
        raise KeyboardInterrupt
    got = robot.commands(2)
    assert [(c.linear.x, c.angular.z) for c in got] == [(0.4, 0.2), (0.0, 0.0)]


def test_jackal_no_image_is_a_one_line_error() -> None:
    cfg = config(first_frame_timeout_s=0.3)
    with (
        JackalPlatform(cfg) as platform,
        pytest.raises(
            DataError,
            match=r"platform.topics.image: no sensor_msgs/Image on /t\d+_\d+/image \(domain",
        ),
    ):
        next(platform.frames())


def test_jackal_unsupported_encoding_names_topic_and_frame(robot_for: Any) -> None:
    cfg = config()
    robot = robot_for(cfg)
    with JackalPlatform(cfg) as platform:
        robot.wait_matched()
        robot.image(1.0, encoding="bayer_rggb8")
        with pytest.raises(DataError, match=r"image: frame 0: unsupported image encoding 'bayer"):
            next(platform.frames())


def test_jackal_compressed_png_topic(robot_for: Any) -> None:
    cfg = config(topics={"image_format": "compressed"})
    robot = robot_for(cfg)
    ok, png = cv2.imencode(".png", IMAGE)
    assert ok
    with JackalPlatform(cfg) as platform:
        robot.wait_matched()
        robot.camera.write(msgs.CompressedImage(msgs.Header(msgs.Time(3, 0), "c"), "png", png))
        frame = next(platform.frames())
    assert np.array_equal(frame.image, IMAGE) and frame.t == 3.0


def test_jackal_ends_after_idle(robot_for: Any) -> None:
    cfg = config(end_after_idle_s=0.3)
    robot = robot_for(cfg)
    with JackalPlatform(cfg) as platform:
        robot.wait_matched()
        robot.image(1.0)
        start = time.monotonic()
        frames = list(platform.frames())
    assert len(frames) == 1 and 0.25 < time.monotonic() - start < 3.0


def test_jackal_watchdog_repeats_stop_once_per_timeout() -> None:
    now = [0.0]
    stops: list[float] = []
    dog = Watchdog(1.0, lambda: stops.append(now[0]), clock=lambda: now[0])
    for t in (0.5, 0.99, 1.0, 1.5, 2.0, 2.2):
        now[0] = t
        dog.check()
    dog.feed()
    now[0] = 2.9
    dog.check()
    now[0] = 3.3
    dog.check()
    assert stops == [1.0, 2.0, 3.3]


def test_jackal_rclpy_backend_without_ros_says_what_to_source(monkeypatch: Any) -> None:
    monkeypatch.setitem(sys.modules, "rclpy", None)
    with pytest.raises(UserError, match="rclpy is not importable; source a ROS 2"):
        JackalPlatform(config(backend="rclpy"))


def test_jackal_plugins_import_without_middleware() -> None:
    """`tauframe plugins` must work without the ros extra: nothing heavy at import."""
    code = (
        "import sys, tauframe.plugins.platforms.jackal, tauframe.plugins.platforms.rosbag,"
        " tauframe.io.record, tauframe.ros.simbridge;"
        "bad = [m for m in sys.modules if m.split('.')[0] in ('cyclonedds', 'rosbags', 'rclpy')];"
        "print(bad); sys.exit(1 if bad else 0)"
    )
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr
