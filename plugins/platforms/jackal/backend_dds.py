"""The ``dds`` backend: a Cyclone DDS participant speaking ROS 2's wire conventions.

No ROS install is needed: :mod:`tauframe.ros.msgs` defines the message types as
rmw_cyclonedds names and encodes them, so ROS 2 nodes on the same domain exchange
samples with this one (``ros2 topic echo /cmd_vel`` shows its commands).
"""

from __future__ import annotations

import threading
from typing import Any

from tauframe.ros import dds, msgs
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

from .config import JackalConfig


class DdsBackend:
    def __init__(self, config: JackalConfig) -> None:
        self.config = config
        self.dropped = 0
        self._lock = threading.Lock()
        self._session: dds.Session | None = None
        self._image: dds.Reader | None = None
        self._odom: dds.Reader | None = None
        self._imu: dds.Reader | None = None
        self._cmd: Any = None
        self._joints: dds.Reader | None = None
        self._pan: Any = None

    def open(self) -> None:
        c = self.config
        session = dds.Session(c.domain_id, c.dds)
        self._session = session
        image_type = msgs.CompressedImage if c.topics.image_format == "compressed" else msgs.Image
        self._image = session.reader(c.topics.image, image_type, c.qos.image)
        if c.topics.odometry is not None:
            self._odom = session.reader(c.topics.odometry, msgs.Odometry, c.qos.state)
        if c.topics.imu is not None:
            self._imu = session.reader(c.topics.imu, msgs.Imu, c.qos.state)
        cmd_type = msgs.TwistStamped if c.cmd_type == "twist_stamped" else msgs.Twist
        self._cmd = session.writer(c.topics.cmd_vel, cmd_type, c.qos.cmd_vel)
        if c.topics.joint_states is not None:
            self._joints = session.reader(c.topics.joint_states, msgs.JointState, c.qos.state)
        if c.topics.pan_command is not None:
            self._pan = session.writer(c.topics.pan_command, msgs.Float64, c.qos.cmd_vel)

    def close(self) -> None:
        with self._lock:
            self._image = self._odom = self._imu = self._cmd = None
            self._joints = self._pan = None
            if self._session is not None:
                self._session.close()
            self._session = None

    def wait_image(self, timeout_s: float) -> RawImage | None:
        reader = self._image
        if reader is None:
            return None
        samples = reader.take()
        if not samples and reader.wait(timeout_s):
            samples = reader.take()
        if not samples:
            return None
        self.dropped += len(samples) - 1
        return raw_image_of(samples[-1], self.config.topics.image_format == "compressed")

    def take_odometry(self) -> list[OdomSample]:
        return [odom_of(m) for m in self._odom.take()] if self._odom is not None else []

    def take_imu(self) -> list[ImuSample]:
        return [imu_of(m) for m in self._imu.take()] if self._imu is not None else []

    def take_joints(self) -> list[JointSample]:
        if self._joints is None:
            return []
        got = (joint_of(m, self.config.pan_joint) for m in self._joints.take())
        return [j for j in got if j is not None]

    def publish_pan(self, angle: float) -> None:
        with self._lock:
            if self._pan is not None:
                self._pan.write(msgs.Float64(float(angle)))

    def publish(self, v: float, u: float, stamp_s: float) -> None:
        twist = msgs.Twist(msgs.Vector3(v, 0.0, 0.0), msgs.Vector3(0.0, 0.0, u))
        sample: Any = twist
        if self.config.cmd_type == "twist_stamped":
            sec, nanosec = s_to_stamp(stamp_s)
            header = msgs.Header(msgs.Time(sec, nanosec), self.config.frames.base)
            sample = msgs.TwistStamped(header, twist)
        with self._lock:
            if self._cmd is not None:
                self._cmd.write(sample)

    def flush(self, timeout_s: float) -> None:
        with self._lock:
            writer = self._cmd
        if writer is not None and writer.get_matched_subscriptions():
            dds.flush(writer, timeout_s)

    def describe(self) -> dict[str, Any]:
        c = self.config
        return {
            "backend": "dds",
            "dds_topics": {
                name: dds.dds_topic(topic)
                for name, topic in (
                    ("image", c.topics.image),
                    ("odometry", c.topics.odometry),
                    ("imu", c.topics.imu),
                    ("cmd_vel", c.topics.cmd_vel),
                    ("pan_command", c.topics.pan_command),
                    ("joint_states", c.topics.joint_states),
                )
                if topic is not None
            },
        }
