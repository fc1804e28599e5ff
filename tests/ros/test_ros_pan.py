"""The camera pan joint on the ROS 2 wire: the gaze's position command on
std_msgs/Float64, the joint's state on sensor_msgs/JointState, over real DDS on
loopback between the jackal platform and sim-bridge's simulated robot."""

from __future__ import annotations

import math
import threading
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("cyclonedds")

from support.ros import LOOPBACK, domain_id, robot_topics

from tauframe.config.model import validate
from tauframe.core.pipeline import FrameResult, Pipeline
from tauframe.extend.registry import Registry
from tauframe.ros.convert import joint_of
from tauframe.ros.simbridge import Bridge, sim_platform


def _config(tmp_path: Path, domain: int) -> dict[str, Any]:
    sim = {
        "type": "pybullet",
        "world": {"kind": "corridor"},
        "camera": {"width": 160, "height": 120, "fps": 10, "pan": {"enabled": True}},
        "robot": {"jitter_offset_m": 0.0, "jitter_yaw_rad": 0.0},
        "renderer": "tiny",
        "max_time_s": 2.0,
        "cache_dir": str(tmp_path),
    }
    return {
        "platform": {
            "type": "jackal",
            "domain_id": domain,
            "dds": LOOPBACK,
            "topics": robot_topics(pan_command="pan/command", joint_states="joint_states"),
            "hfov_deg": 87.0,
            "end_after_idle_s": 1.0,
            "sim": sim,
        },
        "controllers": {
            "spin": {"type": "scripted", "v": 0.2, "steps": [{"until_s": 10.0, "u": 0.4}]}
        },
        "supervisor": {
            "sense_act": {"enabled": False},
            "rules": [{"when": "blind", "use": "spin"}, {"when": "any", "use": "spin"}],
        },
        "gaze": {"enabled": True, "source": "command", "follow_k": 0.0, "settle_s": 100.0},
    }


def test_joint_state_reader_picks_the_named_joint() -> None:
    from tauframe.ros import msgs

    js = msgs.JointState(msgs.Header(msgs.Time(3, 5)), ["tilt", "camera_pan"], [0.1, -0.4], [])
    got = joint_of(js, "camera_pan")
    assert got is not None and got.position == -0.4 and got.velocity is None
    assert got.stamp_s == pytest.approx(3.0 + 5e-9)
    assert joint_of(js, "wheel") is None


@pytest.mark.sim
def test_gaze_over_dds_keeps_the_camera_heading_while_the_body_turns(
    registry: Registry, tmp_path: Path
) -> None:
    """The body turns at 0.4 rad/s for 2 s; the robot end commands the pan on the
    Float64 topic and reads it back from JointState: the camera's heading in the world
    (odometry yaw + pan) stays within a frame's turn of where it started, and the
    camera-frame omega the robot end derives (IMU + pan rate) shows no yaw."""
    if "pybullet" not in registry.names("platform"):
        pytest.skip("platform 'pybullet' is not registered")
    config = validate(_config(tmp_path, domain_id()), registry, "test")
    wire, sim = sim_platform(config, registry, "test")
    bridge = Bridge(wire, sim, connect_timeout_s=10.0)
    out: dict[str, Any] = {}
    thread = threading.Thread(target=lambda: out.update(bridge.run()))
    thread.start()
    results: list[FrameResult] = []
    pipeline = Pipeline(config, registry)
    n = pipeline.run(results.append)
    thread.join(timeout=30)
    assert not thread.is_alive()
    assert n == out["frames_published"] >= 20 and out["command_timeouts"] == 0
    assert out["pan_commands_received"] >= 19
    frames = [r.frame for r in results]
    pans = [f.motion.pan if f.motion is not None else None for f in frames]
    assert all(p is not None for p in pans)
    yaws = [f.truth.yaw if f.truth is not None else None for f in frames]
    assert all(y is not None for y in yaws)
    body_turn = float(yaws[-1]) - float(yaws[0])  # type: ignore[arg-type]
    assert body_turn == pytest.approx(0.4 * 1.9, abs=0.1)  # the body did turn
    heading = [float(y) + float(p) for y, p in zip(yaws, pans, strict=True)]  # type: ignore[arg-type]
    assert max(abs(h - heading[0]) for h in heading) < 0.4 * 0.1 + 0.01, heading
    assert float(pans[-1]) == pytest.approx(-body_turn, abs=0.05)  # type: ignore[arg-type]
    spins = [abs(float(f.omega[1])) for f in frames[3:] if f.omega is not None]
    assert len(spins) >= 15 and max(spins) < 0.05, spins  # the body's 0.4 rad/s: gone
    assert pipeline.platform.metrics()["pan_commands_sent"] == n
    assert not math.isnan(heading[-1])
