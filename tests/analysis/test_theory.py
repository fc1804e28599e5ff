"""tauframe.analysis.theory against perception and simulation, never against its own formulas.

Perception: a feature is projected with a pinhole camera at two nearby poses of a
robot driving straight, and tau = |r| / |dr/dt| is taken from the two image points,
as the tau estimator does. Dynamics: eigenvalues against simulated responses of the
linearised and the nonlinear corridor models.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from tauframe.plugins.tau.magnitude import MagnitudeConfig, MagnitudeTau

from tauframe.analysis import theory
from tauframe.core.types import CameraModel, FloatArray, Flow

CAM = CameraModel.from_hfov(640, 480, math.radians(70.0))
#: paper5 ROI centres in a 640 px, 70 degree camera: fl at x = 80, l at x = 213.3
ALPHA_F = theory.viewing_angle(80.0, CAM)
ALPHA_M = theory.viewing_angle(640 * 4 / 12, CAM)


def project(
    x: float, y: float, theta: float, phi: float, feature: tuple[float, float, float]
) -> FloatArray:
    """Pixel of a 3-D feature (xf, yf, height above the lens) seen from pose (x, y,
    theta) by a camera rotated by phi: camera x right, y down, z along the axis."""
    xf, yf, zf = feature
    yaw = theta + phi
    fwd = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    right = np.array([math.sin(yaw), -math.cos(yaw), 0.0])
    down = np.array([0.0, 0.0, -1.0])
    rel = np.array([xf - x, yf - y, zf])
    X, Y, Z = rel @ right, rel @ down, rel @ fwd
    assert Z > 0, "feature behind the camera"
    return np.array([CAM.cx + CAM.fx * X / Z, CAM.cy + CAM.fy * Y / Z])


def finite_difference_tau(
    pose: tuple[float, float, float], v: float, phi: float, feature: tuple[float, float, float]
) -> float:
    """|r| / |dr/dt| from the images at t -+ h of a robot driving straight."""
    x, y, theta = pose
    h = 1e-4
    pts = [
        project(
            x + s * v * h * math.cos(theta), y + s * v * h * math.sin(theta), theta, phi, feature
        )
        for s in (-1.0, 0.0, 1.0)
    ]
    r = np.hypot(*(pts[1] - [CAM.cx, CAM.cy]))
    rdot = np.hypot(*((pts[2] - pts[0]) / (2 * h)))
    return float(r / rdot)


POSES = [(0.0, 0.0, 0.0), (1.0, -0.5, 0.3), (-2.0, 1.0, -0.7)]
FEATURES = [(6.0, 1.5), (4.0, -2.0), (8.0, 0.7)]


@pytest.mark.parametrize("pose", POSES)
@pytest.mark.parametrize("offset", FEATURES)
@pytest.mark.parametrize("height", [0.0, 0.8, -0.4])
def test_geometric_tau_matches_forward_camera_perception(
    pose: tuple[float, float, float], offset: tuple[float, float], height: float
) -> None:
    x, y, theta = pose
    s, d = offset  # ahead / left of the robot
    xf = x + s * math.cos(theta) - d * math.sin(theta)
    yf = y + s * math.sin(theta) + d * math.cos(theta)
    measured = finite_difference_tau(pose, 0.8, 0.0, (xf, yf, height))
    assert theory.geometric_tau(x, y, theta, xf, yf, 0.8) == pytest.approx(measured, rel=1e-6)
    assert theory.geometric_tau(x, y, theta, xf, yf, 0.8) == pytest.approx(s / 0.8, rel=1e-12)


@pytest.mark.parametrize("pose", POSES)
@pytest.mark.parametrize("offset", FEATURES)
@pytest.mark.parametrize("phi", [0.05, -0.2, 0.5])
def test_perceived_tau_matches_rotated_camera_perception(
    pose: tuple[float, float, float], offset: tuple[float, float], phi: float
) -> None:
    x, y, theta = pose
    s, d = offset
    xf = x + s * math.cos(theta) - d * math.sin(theta)
    yf = y + s * math.sin(theta) + d * math.cos(theta)
    measured = finite_difference_tau(pose, 1.3, phi, (xf, yf, 0.0))
    predicted = theory.perceived_tau(x, y, theta, xf, yf, 1.3, phi)
    assert predicted == pytest.approx(measured, rel=1e-6)
    # a rotated camera does not see the time-to-transit: the error is real
    assert abs(predicted - theory.geometric_tau(x, y, theta, xf, yf, 1.3)) > 0.01


def test_perceived_tau_matches_the_magnitude_estimator() -> None:
    """The plugin that computes tau in a run gives the same number from the same flow."""
    phi, v, feature = 0.3, 1.0, (5.0, 1.2, 0.0)
    h = 1e-4
    p0 = project(0.0, 0.0, 0.0, phi, feature)
    p1 = project(v * h, 0.0, 0.0, phi, feature)
    flow = Flow(np.array([0]), p0[None], p1[None], ((p1 - p0) / h)[None], np.array([True]), h)
    field = MagnitudeTau(MagnitudeConfig()).estimate(flow, CAM, None)
    expected = theory.perceived_tau(0.0, 0.0, 0.0, feature[0], feature[1], v, phi)
    assert field.tau[0] == pytest.approx(expected, rel=1e-3)


@pytest.mark.parametrize("s,d", [(6.0, 1.5), (3.0, -1.0), (10.0, 4.0)])
def test_straight_line_small_phi_expansion_is_first_order(s: float, d: float) -> None:
    exact = [theory.straight_line_tau(s, d, 1.0, p) for p in (1e-2, 5e-3)]
    approx = [theory.straight_line_tau_small_phi(s, d, 1.0, p) for p in (1e-2, 5e-3)]
    errors = [abs(e - a) for e, a in zip(exact, approx, strict=True)]
    assert errors[0] > 0
    # the remainder is O(phi^2): halving phi quarters it
    assert errors[1] / errors[0] == pytest.approx(0.25, rel=0.05)
    assert theory.straight_line_tau(s, d, 1.0, 0.0) == pytest.approx(s)


def test_straight_line_tau_on_the_path_is_infinite_and_behind_is_nan() -> None:
    assert theory.straight_line_tau(5.0, 0.0, 1.0, 0.2) == math.inf
    assert math.isnan(theory.straight_line_tau(-5.0, 1.0, 1.0, 0.0))


@pytest.mark.parametrize("alpha", [ALPHA_F, -ALPHA_M, 0.9])
@pytest.mark.parametrize("state", [(0.0, 0.0), (0.3, 0.1), (-0.5, -0.2)])
def test_wall_tau_is_the_tau_of_the_projected_wall_point(
    alpha: float, state: tuple[float, float]
) -> None:
    """Find the wall point the ray hits, project it, measure its tau."""
    y, theta = state
    r, v = 1.2, 0.7
    psi = theta + alpha
    wall = r if math.sin(psi) > 0 else -r
    rho = (wall - y) / math.sin(psi)
    point = (rho * math.cos(psi), y + rho * math.sin(psi), 0.3)
    assert project(0.0, y, theta, 0.0, point)[0] == pytest.approx(
        CAM.cx - CAM.fx * math.tan(alpha), abs=1e-6
    )
    measured = finite_difference_tau((0.0, y, theta), v, 0.0, point)
    assert theory.wall_tau(alpha, y, theta, r, v) == pytest.approx(measured, rel=1e-6)


# --- dynamics ----------------------------------------------------------------------------


STEPS = np.array([1e-6, 1e-7])


@pytest.mark.parametrize(
    "kf,km,r,v", [(0.2, 0.1, 1.0, 0.5), (0.3, 0.05, 0.5, 2.0), (0.05, 0.4, 1.5, 1.0)]
)
def test_balancing_closed_form_matches_numerical_jacobian(
    kf: float, km: float, r: float, v: float
) -> None:
    field = theory.balancing_field(kf, km, ALPHA_F, ALPHA_M, r, v)
    numeric = theory.numerical_jacobian(field, np.zeros(2), STEPS)
    np.testing.assert_allclose(
        theory.balancing_jacobian(kf, km, ALPHA_F, ALPHA_M, r, v), numeric, rtol=1e-5, atol=1e-9
    )
    eig = sorted(np.linalg.eigvals(numeric), key=lambda e: (e.real, e.imag))
    closed = theory.balancing_eigenvalues(kf, km, ALPHA_F, ALPHA_M, r, v)
    np.testing.assert_allclose(np.array(closed), np.array(eig), rtol=1e-5)


def test_balancing_eigenvalues_with_kf_in_place_of_km_are_wrong() -> None:
    """The paper's printed form (k_f twice) only agrees when k_f = k_m."""
    kf, km, r, v = 0.3, 0.05, 0.5, 2.0
    numeric = theory.numerical_jacobian(
        theory.balancing_field(kf, km, ALPHA_F, ALPHA_M, r, v), np.zeros(2), STEPS
    )
    true = sorted(np.linalg.eigvals(numeric), key=lambda e: (e.real, e.imag))
    printed = theory.balancing_eigenvalues(kf, kf, ALPHA_F, ALPHA_M, r, v)
    assert abs(printed[0] - true[0]) > 0.1


def decay_rate(t: FloatArray, y: FloatArray) -> float:
    """Slope of log|y| fitted over the second half of a monotone response."""
    half = len(t) // 2
    return float(np.polyfit(t[half:], np.log(np.abs(y[half:])), 1)[0])


def zero_crossings(t: FloatArray, y: FloatArray) -> FloatArray:
    i = np.nonzero(np.sign(y[1:]) != np.sign(y[:-1]))[0]
    crossings: FloatArray = t[i] - y[i] * (t[i + 1] - t[i]) / (y[i + 1] - y[i])
    return crossings


def test_balancing_overdamped_decay_matches_the_slow_eigenvalue() -> None:
    kf, km, r, v = 0.2, 0.1, 1.0, 0.5
    slow = max(e.real for e in theory.balancing_eigenvalues(kf, km, ALPHA_F, ALPHA_M, r, v))
    field = theory.balancing_field(kf, km, ALPHA_F, ALPHA_M, r, v)
    jac = theory.balancing_jacobian(kf, km, ALPHA_F, ALPHA_M, r, v)
    x0 = np.array([0.02, 0.0])
    t, xs = theory.simulate(field, x0, 30.0, 0.005)
    tl, xl = theory.simulate(lambda x: jac @ x, x0, 30.0, 0.005)
    assert decay_rate(t, xs[:, 0]) == pytest.approx(slow, rel=0.02)
    assert decay_rate(tl, xl[:, 0]) == pytest.approx(slow, rel=0.01)
    assert np.all(np.sign(xs[:, 0]) == 1)  # overdamped: never crosses the centre line


def test_balancing_oscillation_period_matches_the_eigenvalues() -> None:
    kf, km, r, v = 0.3, 0.05, 0.5, 2.0
    lam = theory.balancing_eigenvalues(kf, km, ALPHA_F, ALPHA_M, r, v)[1]
    assert lam.imag > 0
    field = theory.balancing_field(kf, km, ALPHA_F, ALPHA_M, r, v)
    t, xs = theory.simulate(field, np.array([0.01, 0.0]), 20.0, 0.002)
    period = 2 * float(np.mean(np.diff(zero_crossings(t, xs[:, 0]))))
    assert period == pytest.approx(2 * math.pi / lam.imag, rel=0.01)


@pytest.mark.parametrize("side", ["left", "right"])
def test_single_wall_response_matches_the_paper_eigenvalues(side: str) -> None:
    k, c, r, v = 0.5, 1.0, 1.0, 0.5
    assert k < 4 / (theory.cot(ALPHA_F) * c * c)  # the paper's oscillation condition
    lam = theory.single_wall_eigenvalues(k, c, ALPHA_F)[1]
    y_rest = theory.single_wall_rest(c, ALPHA_F, r, v, side)
    assert abs(y_rest) < r
    field = theory.single_wall_field(k, c, ALPHA_F, r, v, side)
    np.testing.assert_allclose(field(np.array([y_rest, 0.0])), 0.0, atol=1e-12)
    numeric = theory.numerical_jacobian(field, np.array([y_rest, 0.0]), STEPS)
    np.testing.assert_allclose(
        theory.single_wall_jacobian(k, c, ALPHA_F, v), numeric, rtol=1e-5, atol=1e-9
    )
    t, xs = theory.simulate(field, np.array([y_rest + 0.01, 0.0]), 30.0, 0.002)
    dev = xs[:, 0] - y_rest
    crossings = zero_crossings(t, dev)
    assert 2 * float(np.mean(np.diff(crossings))) == pytest.approx(2 * math.pi / lam.imag, rel=0.01)
    # the envelope shrinks by exp(Re lambda) per unit time: compare peaks a period apart
    period = 2 * math.pi / lam.imag
    i0 = int(np.argmax(np.abs(dev[t > crossings[1]]))) + int(np.sum(t <= crossings[1]))
    i1 = int(np.argmin(np.abs(t - (t[i0] + period))))
    assert dev[i1] / dev[i0] == pytest.approx(math.exp(lam.real * period), rel=0.03)


def test_single_wall_overdamped_above_the_paper_threshold() -> None:
    c = 2.0
    k = 1.5 * 4 / (theory.cot(ALPHA_F) * c * c)
    eig = theory.single_wall_eigenvalues(k, c, ALPHA_F)
    assert all(abs(e.imag) < 1e-12 and e.real < 0 for e in eig)
    lin = theory.linearise(theory.single_wall_jacobian(k, c, ALPHA_F, 0.5), np.zeros(2))
    assert not lin.oscillatory and lin.stable
    assert lin.damping_ratio is not None and lin.damping_ratio > 1


def test_linearisation_verdicts_of_a_known_oscillator() -> None:
    lin = theory.linearise(np.array([[0.0, 1.0], [-4.0, -0.8]]), np.zeros(2))
    assert lin.oscillatory and lin.stable
    assert lin.natural_frequency == pytest.approx(2.0)
    assert lin.damping_ratio == pytest.approx(0.2)
    assert lin.period_s == pytest.approx(2 * math.pi / math.sqrt(4 - 0.16))
    assert lin.time_constant_s == pytest.approx(1 / 0.4)


def test_find_rest_returns_none_without_a_sign_change() -> None:
    assert theory.find_rest(lambda y, th: 1.0 + y * y, 1.0) is None
    assert theory.find_rest(lambda y, th: 0.3 - y, 1.0) == pytest.approx(0.3, abs=1e-9)


def closed_loop(
    kf: float, km: float, half_width: float, v: float, fps: float, cycles: int
) -> FloatArray:
    """(y, theta) at the start of each sense window of a unicycle steered by the real
    supervisor and tau-balancing law, its readings the model's wall taus."""
    from tauframe.plugins.controllers.tau_balancing import TauBalancing, TauBalancingConfig

    from tauframe.config.settings import SupervisorConfig
    from tauframe.core.supervisor import Supervisor
    from tauframe.core.types import RoiReading

    angles = {"fl": ALPHA_F, "l": ALPHA_M, "r": -ALPHA_M, "fr": -ALPHA_F}
    law = TauBalancing(TauBalancingConfig(v=v, kf=kf, km=km, max_u=100.0))
    sup = Supervisor(
        SupervisorConfig.model_validate(
            {
                "classify": {"left": ["l", "fl"], "right": ["r", "fr"]},
                "sense_act": {"sense_s": 0.4, "act_s": 0.25, "discard": 0.25},
            }
        ),
        {"balance": law},
    )
    y, theta, dt = 1e-5, 0.0, 1.0 / fps  # small: the weaving case grows 1.6x a cycle
    per_cycle = round(0.65 * fps)
    starts = []
    for i in range(cycles * per_cycle + 1):
        if i % per_cycle == 0:
            starts.append((y, theta))
        readings = {
            n: RoiReading(n, theory.wall_tau(a, y, theta, half_width, v), 50)
            for n, a in angles.items()
        }
        cmd = sup.step(i * dt, readings).command
        y, theta = y + cmd.v * math.sin(theta) * dt, theta + cmd.u * dt
    return np.array(starts)


@pytest.mark.parametrize(
    "kf,km,v", [(0.1, 0.01, 0.5), (0.2, 0.1, 1.0), (0.2, 0.1, 0.5)], ids=["slow", "fast", "weave"]
)
def test_sense_act_map_matches_the_supervised_closed_loop(kf: float, km: float, v: float) -> None:
    """x(k) = M^k x(0) for a robot run by the real Supervisor (sense/act in seconds,
    window average without the transient, hold) on the model's readings."""
    jac = theory.balancing_jacobian(kf, km, ALPHA_F, ALPHA_M, 1.0, v)
    step = theory.sense_act_map(jac, 0.4, 0.25, 0.25)
    xs = closed_loop(kf, km, 1.0, v, 400.0, 12)
    predicted = [np.linalg.matrix_power(step, k) @ xs[0] for k in range(len(xs))]
    for k, (got, want) in enumerate(zip(xs, predicted, strict=True)):
        scale = np.abs(want) + 0.02 * np.linalg.norm(want)
        assert np.all(np.abs(got - want) <= 0.06 * scale), k  # frame timing: error ~ 1/fps
    dominant = max(np.linalg.eigvals(step), key=abs)
    lin = theory.Linearisation(np.zeros(2), step, theory.sampled_eigenvalues(step, 0.65))
    assert lin.stable is bool(abs(dominant) < 1)
    if not lin.stable:  # weaving: the offset flips sign from one cycle to the next
        assert dominant.real < -1 and xs[-1, 0] * xs[-2, 0] < 0
        assert lin.oscillatory and lin.period_s == pytest.approx(1.3)
        assert np.linalg.norm(xs[-1]) > 50 * np.linalg.norm(xs[0])
    # the continuous model calls all three stable: the hold is what it misses
    assert all(e.real < 0 for e in theory.balancing_eigenvalues(kf, km, ALPHA_F, ALPHA_M, 1.0, v))
