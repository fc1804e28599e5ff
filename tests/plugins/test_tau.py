"""Tau estimators against exact motion: analytic flow and rendered PlaneScene frames."""

from __future__ import annotations

import numpy as np
import pytest
from tauframe.plugins.detectors.orb import OrbConfig, OrbDetector
from tauframe.plugins.flow.pyrlk import PyrLK, PyrLKConfig
from tauframe.plugins.tau.magnitude import MagnitudeConfig, MagnitudeTau
from tauframe.plugins.tau.radial import RadialConfig, RadialTau

from tauframe.config.settings import Redetect
from tauframe.core.geometry import forward_speed, project, rotation_matrix, to_camera
from tauframe.core.stages import TauEstimator
from tauframe.core.synthetic import PlaneScene
from tauframe.core.tracker import Tracker
from tauframe.core.types import CameraModel, Flow
from tauframe.extend.registry import Registry

CAM = CameraModel(500.0, 500.0, 320.0, 240.0, 640, 480)


def points_ahead(n: int = 400, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    Z = rng.uniform(4.0, 20.0, n)
    x, y = rng.uniform(-0.6, 0.6, n), rng.uniform(-0.45, 0.45, n)
    return np.stack([x * Z, y * Z, Z], axis=1)


def analytic_flow(
    X: np.ndarray, pose0: np.ndarray, pose1: np.ndarray, dt: float
) -> tuple[Flow, np.ndarray]:
    """Exact flow of static world points between two camera->world poses, and each
    point's depth in the second camera."""
    X1 = to_camera(X, pose1)
    p0, p1 = project(to_camera(X, pose0), CAM), project(X1, CAM)
    return Flow(np.arange(len(X)), p0, p1, (p1 - p0) / dt, np.ones(len(X), bool), dt), X1[:, 2]


def straight(z: float) -> np.ndarray:
    return np.hstack([np.eye(3), np.array([[0.0], [0.0], [z]])])


def truth_ratio(est: TauEstimator, scene: PlaneScene, frames: int) -> np.ndarray:
    """tau_est / (Z / v_forward) per feature over a rendered sequence, with the real
    detector and tracker."""
    tracker = Tracker(OrbDetector(OrbConfig()), PyrLK(PyrLKConfig()), Redetect())
    out = []
    for frame in scene.frames(frames):
        flow, _ = tracker.step(frame)
        if not len(flow):
            continue
        field = est.estimate(flow, frame.camera, frame.omega)
        assert frame.truth is not None and frame.truth.depth is not None
        xi, yi = np.rint(field.points).astype(int).T
        xi, yi = np.clip(xi, 0, frame.camera.width - 1), np.clip(yi, 0, frame.camera.height - 1)
        tau_true = frame.truth.depth[yi, xi] / frame.truth.v_forward
        out.append(field.tau / tau_true)
    return np.concatenate(out)


def test_tau_estimators_are_registered(registry: Registry) -> None:
    assert {"magnitude", "radial"} <= set(registry.names("tau"))


@pytest.mark.parametrize("est", [MagnitudeTau(MagnitudeConfig()), RadialTau(RadialConfig())])
def test_tau_zoom_forms_are_exact_at_their_times(est: MagnitudeTau | RadialTau) -> None:
    """Forward motion: the forward form gives Z0 / v (the previous frame's tau), the
    midpoint form (Z0 + Z1) / 2v (the tau at the interval's midpoint time)."""
    X = points_ahead()
    v, dt = 2.0, 0.1
    flow, Z1 = analytic_flow(X, straight(0.0), straight(v * dt), dt)
    Z0 = X[:, 2]
    for form, expected in (("forward", Z0 / v), ("midpoint", (Z0 + Z1) / (2 * v))):
        e = type(est)(est.config.model_copy(update={"form": form}))  # type: ignore[arg-type]
        field = e.estimate(flow, CAM, None)
        assert len(field) == len(X) and field.n_dropped == 0
        np.testing.assert_allclose(field.tau, expected, rtol=1e-9)


@pytest.mark.parametrize(
    "est", [MagnitudeTau(MagnitudeConfig()), RadialTau(RadialConfig())], ids=["magnitude", "radial"]
)
def test_tau_zoom_rendered_median_error_within_2pct(est: TauEstimator) -> None:
    ratio = truth_ratio(est, PlaneScene(fps=10, z0=8.0, v=1.0), frames=8)
    assert len(ratio) > 1000
    assert np.median(np.abs(ratio - 1.0)) <= 0.02


def test_tau_midpoint_form_less_biased_than_forward() -> None:
    """At 5 Hz and tau ~5 s the one-frame lag of the forward form is ~4 %: the forward
    form is dt high, the midpoint form dt / 2 (both against the current frame)."""
    scene = PlaneScene(fps=5, z0=6.0, v=1.0)
    fwd = np.median(truth_ratio(MagnitudeTau(MagnitudeConfig(form="forward")), scene, 6)) - 1
    mid = np.median(truth_ratio(MagnitudeTau(MagnitudeConfig(form="midpoint")), scene, 6)) - 1
    assert abs(mid) < 0.6 * abs(fwd)
    assert 0.025 < fwd < 0.05  # dt / tau = 0.2 / ~5.5
    assert 0.01 < mid < 0.027


@pytest.mark.parametrize("cls", [MagnitudeTau, RadialTau])
def test_tau_derotation_analytic_rotation_plus_translation(cls: type) -> None:
    """Driving along an arc (the chord along the mid-interval heading, as a unicycle
    with the camera on its axis): derotated tau matches Z / v, raw tau does not."""
    X = points_ahead()
    dt, v = 0.1, 1.0
    omega = np.array([0.02, -0.3, 0.05])
    chord = rotation_matrix(omega * dt / 2) @ np.array([0.0, 0.0, v * dt])
    pose1 = np.hstack([rotation_matrix(omega * dt), chord[:, None]])
    flow, Z1 = analytic_flow(X, straight(0.0), pose1, dt)
    truth = Z1 / forward_speed(straight(0.0), pose1, dt)
    mid = cls(cls.Config(form="midpoint", derotate=True)).estimate(flow, CAM, omega)
    raw = cls(cls.Config(form="midpoint", derotate=False)).estimate(flow, CAM, omega)
    # the midpoint form is the tau half a frame earlier: dt / 2 above the current one
    err = mid.tau / (truth[mid.ids] + dt / 2) - 1
    assert len(mid) == len(X) and np.median(np.abs(err)) < 0.01
    assert np.median(np.abs(raw.tau / truth[raw.ids] - 1)) > 0.3
    # the forward form's r1 is in the end-of-interval orientation, whose focus of
    # expansion is f tan(theta / 2) off the principal point on an arc
    fwd = cls(cls.Config(form="forward", derotate=True)).estimate(flow, CAM, omega)
    assert np.median(np.abs(fwd.tau / (truth + dt) - 1)) > 3 * np.median(np.abs(err))


def test_tau_derotation_rendered_turn_within_5pct() -> None:
    scene = PlaneScene(fps=30, z0=8.0, v=1.0, yaw_rate=0.3)
    for est in (
        MagnitudeTau(MagnitudeConfig(derotate=True)),
        RadialTau(RadialConfig(derotate=True)),
    ):
        assert abs(np.median(truth_ratio(est, scene, 10)) - 1) < 0.05
    raw = truth_ratio(MagnitudeTau(MagnitudeConfig()), scene, 10)
    assert np.median(raw) < 0.5  # the rotational flow dwarfs the translational one


def test_tau_derotate_needs_omega() -> None:
    X = points_ahead()
    flow, _ = analytic_flow(X, straight(0.0), straight(0.1), 0.1)
    on = MagnitudeTau(MagnitudeConfig(derotate=True))
    off = MagnitudeTau(MagnitudeConfig(derotate=False))
    omega = np.array([0.0, 0.2, 0.0])
    np.testing.assert_array_equal(
        on.estimate(flow, CAM, None).tau, off.estimate(flow, CAM, None).tau
    )
    np.testing.assert_array_equal(
        off.estimate(flow, CAM, omega).tau, off.estimate(flow, CAM, None).tau
    )
    assert not np.allclose(on.estimate(flow, CAM, omega).tau, off.estimate(flow, CAM, None).tau)


def test_tau_radial_sign_negative_for_receding() -> None:
    X = points_ahead()
    v, dt = -1.5, 0.1  # backing away
    flow, Z1 = analytic_flow(X, straight(0.0), straight(v * dt), dt)
    kept = RadialTau(RadialConfig(negative="keep")).estimate(flow, CAM, None)
    assert len(kept) == len(X) and (kept.tau < 0).all()
    np.testing.assert_allclose(kept.tau, (X[:, 2] + Z1) / (2 * v), rtol=1e-9)
    dropped = RadialTau(RadialConfig()).estimate(flow, CAM, None)  # default: drop
    assert len(dropped) == 0 and dropped.n_dropped == len(X)
    mag = MagnitudeTau(MagnitudeConfig()).estimate(flow, CAM, None)
    assert (mag.tau > 0).all()  # |r| / |dr/dt| cannot tell receding from approaching


@pytest.mark.parametrize("est", [MagnitudeTau(MagnitudeConfig()), RadialTau(RadialConfig())])
def test_tau_nonfinite_dropped_and_counted(est: TauEstimator) -> None:
    """Zero flow (tau infinite), a feature at the centre (r = 0, tau 0) and a finite one."""
    p0 = np.array([[400.0, 300.0], [320.0, 240.0], [420.0, 310.0]])
    p1 = np.array([[400.0, 300.0], [320.0, 240.0], [425.0, 313.5]])
    flow = Flow(np.array([7, 8, 9]), p0, p1, (p1 - p0) / 0.1, np.ones(3, bool), 0.1)
    field = est.estimate(flow, CAM, None)
    assert field.ids.tolist() == [9] and field.n_dropped == 2
    assert np.isfinite(field.tau).all() and (field.tau > 0).all()


def test_tau_centre_choice_matters_off_the_principal_point() -> None:
    cam = CameraModel(500.0, 500.0, 300.0, 250.0, 640, 480)
    X = points_ahead()
    flow, _ = analytic_flow(X, straight(0.0), straight(0.2), 0.1)
    pp = MagnitudeTau(MagnitudeConfig(centre="principal_point")).estimate(flow, cam, None)
    ic = MagnitudeTau(MagnitudeConfig(centre="image_centre")).estimate(flow, cam, None)
    r = np.hypot(*(flow.points - [320.0, 240.0]).T)
    np.testing.assert_allclose(ic.tau, r / np.hypot(*flow.velocities.T))
    assert not np.allclose(pp.tau, ic.tau)
