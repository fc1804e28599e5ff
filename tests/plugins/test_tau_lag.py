"""Exact derotation (``derotation: exact``) and ``at: frame``: on noise-free flows of
static points, with a camera turning at KITTI's 2.5 deg per frame and heading off
its axis, both tau stages read the current frame's true tau Z1 / v_z exactly (issue
13: the centre ROI, where r is small and a few percent of r is the whole error)."""

from __future__ import annotations

import numpy as np
import pytest
from tauframe.plugins.tau.magnitude import MagnitudeConfig, MagnitudeTau
from tauframe.plugins.tau.radial import RadialConfig, RadialTau

from tauframe.core.geometry import (
    flow_terms,
    image_of_direction,
    rotation_matrix,
    rotational_flow,
)
from tauframe.core.types import CameraModel, Flow, Frame

CAM = CameraModel(718.856, 718.856, 607.19, 185.22, 1241, 376)  # KITTI's grey camera
DT = 0.1
OMEGA = np.array([0.02, -0.44, 0.01])  # rad/s: 2.5 deg of yaw per frame, a little pitch


def turning_flow(n: int = 300, seed: int = 0) -> tuple[Flow, np.ndarray, np.ndarray]:
    """Static points 5-80 m ahead; camera 1 is camera 0 rotated by exp(OMEGA DT) and
    moved 1 m (10 m/s) along a direction 3 deg off its axis. Returns the flow, the
    current frame's true tau Z1 / v_z and the camera's velocity in camera 1."""
    rng = np.random.default_rng(seed)
    p1 = np.column_stack([rng.uniform(20, 1220, n), rng.uniform(20, 356, n)])
    Z1 = rng.uniform(5.0, 80.0, n)
    X1 = np.column_stack([(p1[:, 0] - CAM.cx) / CAM.fx * Z1, (p1[:, 1] - CAM.cy) / CAM.fy * Z1, Z1])
    R = rotation_matrix(OMEGA * DT)  # camera-1 coordinates -> camera-0 coordinates
    heading = np.array([np.sin(np.radians(3.0)), 0.01, np.cos(np.radians(3.0))])
    vel0 = 10.0 * heading  # m/s in camera 0
    X0 = X1 @ R.T + vel0 * DT
    p0 = np.column_stack(
        [CAM.fx * X0[:, 0] / X0[:, 2] + CAM.cx, CAM.fy * X0[:, 1] / X0[:, 2] + CAM.cy]
    )
    vel1 = R.T @ vel0
    flow = Flow(np.arange(n), p0, p1, (p1 - p0) / DT, np.ones(n, bool), DT)
    return flow, Z1 / vel1[2], vel1


def test_flow_terms_exact_derotation_points_from_the_current_velocitys_image() -> None:
    """Derotated exactly, every displacement lies on the line from the image of the
    current frame's velocity through p1."""
    flow, _, vel1 = turning_flow()
    e = image_of_direction(vel1, CAM)
    assert e is not None
    _, v = flow_terms(flow, CAM, "principal_point", "forward", OMEGA, exact=True)
    radial = flow.points - e
    cos = (
        np.einsum("ij,ij->i", radial, v)
        / np.linalg.norm(radial, axis=1)
        / np.linalg.norm(v, axis=1)
    )
    off = np.degrees(np.arccos(np.clip(cos, -1, 1)))
    assert float(np.max(off)) < 0.01
    # the linear rotational flow at the midpoint: the same to second order, which at
    # this rate is a 2 % error in the speed, hence in tau (median over the image)
    linear = flow.velocities - rotational_flow((flow.points0 + flow.points) / 2, CAM, OMEGA)
    rel = np.linalg.norm(linear - v, axis=1) / np.linalg.norm(v, axis=1)
    assert 0.01 < float(np.median(rel)) < 0.05


@pytest.mark.parametrize("kind", ["magnitude", "radial"])
@pytest.mark.parametrize("form", ["forward", "midpoint"])
def test_tau_at_frame_is_the_current_frames_true_tau(kind: str, form: str) -> None:
    """With the velocity's image as the centre: ``at: interval`` reads the flow's own
    time, dt (forward) or dt / 2 (midpoint) above the current frame's tau; ``at: frame``
    reads Z1 / v_z itself, to 0.01 %."""
    flow, truth, vel1 = turning_flow()
    lag = DT if form == "forward" else DT / 2
    for at, want in (("interval", truth + lag), ("frame", truth)):
        settings = {
            "centre": "foe",
            "foe": {"source": "velocity"},
            "derotate": True,
            "derotation": "exact",
            "form": form,
            "at": at,
        }
        stage = (
            MagnitudeTau(MagnitudeConfig(**settings))
            if kind == "magnitude"
            else RadialTau(RadialConfig(**settings))
        )
        stage.observe(Frame(1, DT, None, CAM, OMEGA, velocity=vel1))  # type: ignore[arg-type]
        field = stage.estimate(flow, CAM, OMEGA)
        assert len(field) == len(truth)
        err = np.abs(field.tau / want[field.ids] - 1)
        assert float(np.max(err)) < 1e-4, (at, float(np.max(err)))


def test_tau_at_frame_drops_a_feature_passed_within_the_interval() -> None:
    """A feature whose flow says it was less than one frame away (tau of the previous
    frame below dt) has no time left at the current frame: dropped, counted, never a
    tau of zero or below."""
    p0 = np.array([[100.0, 100.0], [300.0, 100.0]])
    p1 = np.array([[90.0, 100.0], [299.0, 100.0]])  # r1 = 30 px: 10 px (fast), 1 px
    cam = CameraModel(500.0, 500.0, 120.0, 100.0, 640, 480)
    flow = Flow(np.arange(2), p0, p1, (p1 - p0) / DT, np.ones(2, bool), DT)
    stage = MagnitudeTau(MagnitudeConfig(at="frame"))
    field = stage.estimate(flow, cam, None)
    # |r1| = 30 and 179 px: 30 / 100 - 0.1 = 0.2 s kept; 179 / 10 - 0.1 = 17.8 s
    assert np.allclose(np.sort(field.tau), [0.2, 17.8])
    p0[0], p1[0] = [125.0, 100.0], [70.0, 100.0]  # 55 px at |r1| = 50 px: 0.09 s < dt
    flow = Flow(np.arange(2), p0, p1, (p1 - p0) / DT, np.ones(2, bool), DT)
    field = stage.estimate(flow, cam, None)
    assert field.ids.tolist() == [1] and field.n_dropped == 1
    assert np.all(field.tau > 0)
