"""The ``jackal`` platform's config: the ROS 2 wire plus what the robot end decides."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field

from tauframe.config.settings import Intrinsics
from tauframe.ros.settings import Wire


class JackalConfig(Wire):
    backend: Literal["dds", "rclpy"] = Field(
        "dds", description="dds: Cyclone DDS from pip, no ROS needed; rclpy: a sourced ROS 2"
    )
    node_name: str = Field("tauframe", pattern=r"^[A-Za-z][A-Za-z0-9_]*$")
    ros_args: list[str] = Field(
        default_factory=list, description="rclpy only: extra arguments for rclpy.init"
    )
    camera: Intrinsics | None = Field(None, description="pinhole intrinsics of the image topic")
    hfov_deg: float = Field(60.0, gt=0, lt=180, description="used without intrinsics")
    camera_rpy_deg: tuple[float, float, float] = Field(
        (0.0, 0.0, 0.0),
        description="camera link mounting on base_link (URDF roll, pitch, yaw); 0 = forward",
    )
    omega_source: Literal["auto", "imu", "odometry", "none"] = Field(
        "auto", description="angular velocity for derotation; auto: imu, else odometry"
    )
    stamp: Literal["header", "receipt"] = Field(
        "header", description="frame time: the image header stamp, or the time it arrived"
    )
    cmd_stamp: Literal["now", "image"] = Field(
        "now", description="TwistStamped stamp: wall time, or the stamp of the image it answers"
    )
    max_v: float = Field(1.0, gt=0, description="commands are clamped to |v| <= max_v (m/s)")
    max_u: float = Field(1.5, gt=0, description="commands are clamped to |u| <= max_u (rad/s)")
    watchdog_s: float = Field(0.5, gt=0, description="no frame for this long: publish zero")
    first_frame_timeout_s: float = Field(30.0, gt=0, description="fail if no image by then")
    end_after_idle_s: float | None = Field(
        None, gt=0, description="end the run when images stop for this long (None: never)"
    )
    sim: dict[str, Any] | None = Field(
        None,
        description="tauframe sim-bridge only: the platform config ({type: pybullet, ...})"
        " of the simulated robot that plays this one",
    )

    def omega_from(self) -> str:
        if self.omega_source != "auto":
            return self.omega_source
        if self.topics.imu is not None:
            return "imu"
        return "odometry" if self.topics.odometry is not None else "none"
