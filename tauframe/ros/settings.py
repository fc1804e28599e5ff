"""The ROS 2 side of a robot's config: topics, QoS, frames, domain, DDS transport.

One model shared by the ``jackal`` platform (the robot end) and ``tauframe
sim-bridge`` (the simulated robot), so both ends of the wire read their topic names
and QoS from the same YAML and cannot disagree.
"""

from __future__ import annotations

import re
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator

_TOPIC = re.compile(r"^/?[A-Za-z_][A-Za-z0-9_]*(/[A-Za-z_][A-Za-z0-9_]*)*$")


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


def check_topic(name: str) -> str:
    if not _TOPIC.match(name):
        raise ValueError(
            f"{name!r} is not a ROS 2 topic name (letters, digits, '_' in '/'-separated"
            " tokens that do not start with a digit)"
        )
    return name if name.startswith("/") else "/" + name


class Topics(Strict):
    image: str = Field("/camera/image_raw", description="sensor_msgs/Image or CompressedImage")
    image_format: Literal["raw", "compressed"] = Field(
        "raw", description="raw: sensor_msgs/Image; compressed: sensor_msgs/CompressedImage"
    )
    odometry: str | None = Field(None, description="nav_msgs/Odometry (pose, speed, yaw rate)")
    imu: str | None = Field(None, description="sensor_msgs/Imu (angular velocity)")
    cmd_vel: str = Field("/cmd_vel", description="geometry_msgs/Twist or TwistStamped")
    pan_command: str | None = Field(
        None, description="std_msgs/Float64: the camera pan joint's position command (rad)"
    )
    joint_states: str | None = Field(
        None, description="sensor_msgs/JointState with the camera pan joint (docs/gaze.md)"
    )

    @field_validator("image", "odometry", "imu", "cmd_vel", "pan_command", "joint_states")
    @classmethod
    def _topic(cls, value: str | None) -> str | None:
        return None if value is None else check_topic(value)


class QosSettings(Strict):
    reliability: Literal["best_effort", "reliable"]
    depth: int = Field(ge=1, le=1000, description="history: keep the last N samples")


class QosProfiles(Strict):
    """ROS 2's sensor-data profile for the camera and state, reliable for commands:
    a best-effort reader matches every publisher, and a command must not be lost."""

    image: QosSettings = Field(
        default_factory=lambda: QosSettings(reliability="best_effort", depth=1)
    )
    state: QosSettings = Field(
        default_factory=lambda: QosSettings(reliability="best_effort", depth=100),
        description="odometry and IMU: deep enough to keep every sample between two frames",
    )
    cmd_vel: QosSettings = Field(
        default_factory=lambda: QosSettings(reliability="reliable", depth=10)
    )


class Frames(Strict):
    """Frame ids written into the headers tauframe publishes."""

    base: str = "base_link"
    odom: str = "odom"
    camera: str = "camera_optical_frame"


class DdsSettings(Strict):
    """Cyclone DDS transport for the ``dds`` backend (and the sim bridge).

    All None/default: Cyclone's own defaults or ``CYCLONEDDS_URI``, as a ROS 2 node
    on the same machine would use. ``interface: lo`` with ``peers: [127.0.0.1]`` and
    ``multicast: false`` keeps every packet on the loopback interface.
    """

    interface: str | None = Field(None, description="network interface name, e.g. lo or eth0")
    multicast: bool | None = Field(None, description="False: unicast discovery through peers")
    peers: list[str] = Field(default_factory=list, description="unicast discovery addresses")
    max_participants: int = Field(
        32, ge=1, le=120, description="participant indices probed by unicast discovery"
    )
    config: str | None = Field(
        None, description="a full Cyclone XML config (or file:// URI); overrides the rest"
    )


class Wire(Strict):
    domain_id: int = Field(0, ge=0, le=232, description="ROS_DOMAIN_ID")
    topics: Topics = Field(default_factory=Topics)
    qos: QosProfiles = Field(default_factory=QosProfiles)
    frames: Frames = Field(default_factory=Frames)
    cmd_type: Literal["twist", "twist_stamped"] = Field(
        "twist", description="twist_stamped for ros2_control controllers that expect it"
    )
    dds: DdsSettings = Field(default_factory=DdsSettings)
    pan_joint: str = Field(
        "camera_pan", description="the pan joint's name in sensor_msgs/JointState"
    )
