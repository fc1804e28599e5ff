"""The ``jackal`` platform: a ROS 2 robot over Cyclone DDS or rclpy.

Importing this package needs only pydantic and numpy; cyclonedds or rclpy are
imported when a run opens the configured backend, so ``tauframe plugins`` lists the
platform on a machine without the ``ros`` extra.
"""

from __future__ import annotations

from tauframe.extend.hookspecs import Register, hookimpl

from .platform import JackalPlatform


@hookimpl
def register_platforms(register: Register) -> None:
    register(JackalPlatform)
