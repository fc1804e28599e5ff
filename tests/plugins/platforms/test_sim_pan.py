"""The pybullet camera's pan joint: its dynamics (limits, lag, end stop), and that
the rendered view, the camera-frame omega and the truth follow the joint."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest
from tauframe.plugins.platforms.pybullet_sim.pan import PanConfig, PanJoint
from tauframe.plugins.platforms.pybullet_sim.platform import PybulletConfig, PybulletPlatform

from tauframe.core.geometry import rotational_flow
from tauframe.core.types import CameraAim, Command


def _run(joint: PanJoint, rate: float, angle: float | None, steps: int, dt: float) -> list[float]:
    joint.set(rate, angle)
    return [joint.step(dt) for _ in range(steps)]


def test_pan_rate_step_respects_the_acceleration_and_rate_limits() -> None:
    j = PanJoint(PanConfig(enabled=True, max_rate_rad_s=1.0, max_accel_rad_s2=5.0, substeps=50))
    rates = _run(j, 3.0, None, 10, 0.05)  # asks for 3 rad/s: limited to 1 rad/s
    # 5 rad/s^2 reaches 1 rad/s after 0.2 s: mean rates 0.125, 0.375, 0.625, 0.875, 1
    assert rates[:5] == pytest.approx([0.125, 0.375, 0.625, 0.875, 1.0], abs=0.01)
    assert rates[-1] == pytest.approx(1.0) and j.rate == pytest.approx(1.0)
    # angle = the integral: 0.1 rad of ramp, then 0.3 s at 1 rad/s
    assert j.angle == pytest.approx(0.1 + 0.3, abs=0.005)


def test_pan_lag_is_first_order() -> None:
    j = PanJoint(PanConfig(enabled=True, lag_s=0.2, max_accel_rad_s2=1e6, substeps=200))
    _run(j, 0.5, None, 1, 0.2)  # one time constant: 1 - 1/e of the command
    assert j.rate == pytest.approx(0.5 * (1 - math.exp(-1)), rel=0.02)
    _run(j, 0.5, None, 4, 0.2)
    assert j.rate == pytest.approx(0.5 * (1 - math.exp(-5)), rel=0.02)


def test_pan_stops_at_its_range_and_holds_a_commanded_angle() -> None:
    j = PanJoint(PanConfig(enabled=True, range_rad=0.5, max_rate_rad_s=2.0))
    _run(j, 2.0, None, 30, 1 / 30)  # 2 rad/s for 1 s would be 2 rad
    assert j.angle == pytest.approx(0.5) and j.rate == 0.0
    rates = _run(j, -0.3, None, 3, 1 / 30)  # away from the stop: free again
    assert j.angle < 0.5 and rates[-1] == pytest.approx(-0.3, abs=1e-6)
    j2 = PanJoint(PanConfig(enabled=True, gain=10.0))
    _run(j2, 0.0, 0.2, 60, 1 / 30)  # position loop, 10 /s: settled within 2 s
    assert j2.angle == pytest.approx(0.2, abs=1e-3)
    j3 = PanJoint(PanConfig(enabled=True, max_accel_rad_s2=1e4))  # feed-forward: exact
    _run(j3, 0.15, 0.15 / 30, 1, 1 / 30)
    assert j3.angle == pytest.approx(0.15 / 30, rel=0.03)
    with pytest.raises(ValueError, match="finite"):
        j3.set(math.nan)


def test_pan_is_off_by_default() -> None:
    assert PybulletConfig().camera.pan.enabled is False


def _platform(tmp_path: Path, model: str, **pan: Any) -> PybulletPlatform:
    cfg = PybulletConfig.model_validate(
        {
            "world": {"kind": "corridor"},
            "camera": {"width": 320, "height": 240, "fps": 10, "pan": {"enabled": True, **pan}},
            "robot": {"model": model, "jitter_offset_m": 0.0, "jitter_yaw_rad": 0.0},
            "renderer": "tiny",
            "cache_dir": str(tmp_path),
        }
    )
    return PybulletPlatform(cfg)


@pytest.mark.sim
@pytest.mark.parametrize("model", ["unicycle", "skid_steer"])
def test_rendered_view_turns_with_the_pan(tmp_path: Path, model: str) -> None:
    """A robot standing still, the camera panning left at 0.5 rad/s: the truth and the
    encoder report the angle, omega is a rotation about -y, and the image shifts right
    as a pure rotation of that rate predicts (features tracked with OpenCV's LK)."""
    plat = _platform(tmp_path, model, max_accel_rad_s2=1e3)
    with plat:
        frames = plat.frames()
        for _ in range(3):  # let the skid-steer settle on the floor
            f0 = next(frames)
            plat.apply(Command(0.0, 0.0))
            plat.aim(CameraAim(0.0))
        plat.aim(CameraAim(0.5))
        f1 = next(frames)
        plat.apply(Command(0.0, 0.0))
        plat.aim(CameraAim(0.5))
        f2 = next(frames)
    t1, t2 = f1.truth, f2.truth
    assert t1 is not None and t2 is not None
    pan1, pan2 = getattr(t1, "pan"), getattr(t2, "pan")  # noqa: B009 (SimTruth)
    assert pan2 - pan1 == pytest.approx(0.05, abs=2e-3)  # 0.5 rad/s x 0.1 s
    assert getattr(t2, "pan_rate") == pytest.approx(0.5, abs=0.02)  # noqa: B009
    assert f2.motion is not None and f2.motion.pan == pytest.approx(pan2)
    assert f2.omega is not None
    assert f2.omega[1] == pytest.approx(-0.5, abs=0.02) and abs(f2.omega[0]) < 0.02
    assert float(np.asarray(t2.T_world_cam)[1, 2]) == pytest.approx(math.sin(pan2), abs=0.01)
    p0 = cv2.goodFeaturesToTrack(f1.image, 200, 0.01, 5)
    assert p0 is not None and len(p0) > 30
    p1, ok, _ = cv2.calcOpticalFlowPyrLK(f1.image, f2.image, p0, None, winSize=(15, 15))
    pts0 = p0[ok[:, 0] == 1, 0].astype(float)
    moved = p1[ok[:, 0] == 1, 0].astype(float) - pts0
    # the flow of the mean rate at the midpoint positions (depth-free: a pure rotation)
    mid = pts0 + moved / 2
    predicted = rotational_flow(mid, f2.camera, f2.omega) * (f2.t - f1.t)
    assert float(np.median(moved[:, 0])) > 3.0  # a left pan moves the scene right
    err = np.linalg.norm(moved - predicted, axis=1)
    assert float(np.median(err)) < 0.3, (np.median(err), np.median(moved, axis=0))
    assert f0.truth is not None and getattr(f0.truth, "pan") == 0.0  # noqa: B009


@pytest.mark.sim
def test_frame_velocity_is_the_lens_motion_in_the_panned_camera(tmp_path: Path) -> None:
    """``Frame.velocity`` (ideal odometry of the lens, camera coordinates): a body
    turning left while driving swings the lens, 0.25 m ahead of its turning centre,
    to the left as well; the camera panned right by the gaze sees that direction
    further left again. Its image is where ``foe.source: velocity`` puts the FOE."""
    plat = _platform(tmp_path, "unicycle", max_accel_rad_s2=1e3)
    with plat:
        frames = plat.frames()
        for _ in range(6):
            frame = next(frames)
            plat.apply(Command(0.5, 0.5))
            plat.aim(CameraAim(-0.5))  # cancel the turn: the camera keeps its heading
    assert frame.velocity is not None and frame.motion is not None
    pan = float(frame.motion.pan or 0.0)
    assert pan < -0.1
    lever = plat.config.camera.forward_m
    # in the body's frame the lens moves forward at v and left at u x lever
    body_angle = math.atan2(0.5 * lever, 0.5)
    vx, _, vz = (float(c) for c in frame.velocity)
    assert math.hypot(vx, vz) == pytest.approx(math.hypot(0.5, 0.5 * lever), rel=0.02)
    # camera x is to the right: a direction left of the camera's axis has x < 0
    assert math.atan2(-vx, vz) == pytest.approx(body_angle - pan, abs=0.02)
