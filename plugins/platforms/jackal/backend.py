"""What the platform needs from a ROS 2 middleware, whichever one it is.

Two implementations: :mod:`.backend_dds` (Cyclone DDS from pip) and
:mod:`.backend_rclpy` (a sourced ROS 2). The platform above them owns decoding,
timing, the watchdog and clamping, so both backends are thin and behave alike.
"""

from __future__ import annotations

from typing import Any, Protocol

from tauframe.errors import UserError
from tauframe.ros.convert import ImuSample, JointSample, OdomSample, RawImage

from .config import JackalConfig


class Backend(Protocol):
    #: images that arrived but were superseded by a newer one before being read
    dropped: int

    def open(self) -> None: ...

    def close(self) -> None: ...

    def wait_image(self, timeout_s: float) -> RawImage | None:
        """The newest image queued, waiting up to ``timeout_s``; None if none came."""

    def take_odometry(self) -> list[OdomSample]: ...

    def take_imu(self) -> list[ImuSample]: ...

    def take_joints(self) -> list[JointSample]:
        """The camera pan joint's states received since the last call (none without
        ``topics.joint_states``)."""

    def publish(self, v: float, u: float, stamp_s: float) -> None:
        """Send one velocity command; called from the main and the watchdog thread."""

    def publish_pan(self, angle: float) -> None:
        """Send the pan joint's position command (needs ``topics.pan_command``)."""

    def flush(self, timeout_s: float) -> None:
        """Wait (bounded) until the last command was delivered to reliable readers."""

    def describe(self) -> dict[str, Any]: ...


def make_backend(config: JackalConfig) -> Backend:
    """The configured backend, or a one-line error saying what to install or source."""
    if config.backend == "dds":
        try:
            import cyclonedds  # noqa: F401
        except ImportError:
            raise UserError(
                "platform.backend: dds needs the cyclonedds package: pip install 'tauframe[ros]'"
            ) from None
        from .backend_dds import DdsBackend

        return DdsBackend(config)
    try:
        import rclpy  # noqa: F401
    except ImportError:
        raise UserError(
            "platform.backend: rclpy is not importable; source a ROS 2 (Jazzy) environment"
            " (source /opt/ros/jazzy/setup.bash) or use backend: dds"
        ) from None
    from .backend_rclpy import RclpyBackend

    return RclpyBackend(config)
