"""Shared by the tests/ros/test_ros_*.py files: loopback-only DDS settings, domain ids.

Every DDS test keeps its traffic on ``lo`` (unicast discovery to 127.0.0.1, no
multicast) and uses a domain id derived from the test process id, so two test runs
on one machine, or a ROS 2 system on the default domain 0, never see each other.
"""

from __future__ import annotations

import itertools
import os
import sys
from pathlib import Path

from tauframe.ros.settings import DdsSettings

ROOT = Path(__file__).resolve().parents[2]
LOOPBACK = {"interface": "lo", "multicast": False, "peers": ["127.0.0.1"]}
_topics = itertools.count()


def loopback() -> DdsSettings:
    return DdsSettings.model_validate(LOOPBACK)


def domain_id(offset: int = 0) -> int:
    """A domain for this test process: 1..115 in-process, +116 for child processes."""
    return 1 + (os.getpid() + offset) % 115 + (116 if offset else 0)


def unique_topic(name: str) -> str:
    """A topic no other test in this process uses, so no stale sample leaks between tests."""
    return f"/t{os.getpid()}_{next(_topics)}/{name}"


def robot_topics(**extra: str) -> dict[str, str]:
    """The jackal platform's topics, each unique to this test: image, cmd_vel, imu and
    odometry, plus ``extra`` (config key -> topic name, e.g. pan_command="pan/command")."""
    names = {"image": "image", "cmd_vel": "cmd_vel", "imu": "imu", "odometry": "odom", **extra}
    return {key: unique_topic(name) for key, name in names.items()}


def child_env() -> dict[str, str]:
    """Environment for a child tauframe process: this venv, no inherited DDS config."""
    env = {k: v for k, v in os.environ.items() if k not in ("CYCLONEDDS_URI", "ROS_DOMAIN_ID")}
    env["PYTHONUNBUFFERED"] = "1"
    env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")
    return env
