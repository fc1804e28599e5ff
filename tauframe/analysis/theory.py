"""Closed forms of the paper's geometry and of its steering laws in a corridor.

Equation numbers refer to Boretti, Bich, Zhang and Baillieul, "Visual Navigation
Using Sparse Optical Flow and Time-to-Transit" (eq. 2: time-to-transit, eq. 3: tau
perceived by a rotated camera, eq. 4: straight-line motion). Every formula here is
derived again in docs/control.md and tested against finite-difference perception of
simulated points and against simulation, not copied.

Conventions. World plane (x, y); heading theta counter-clockwise from the x axis; the
robot is a unicycle x' = v cos(theta), y' = v sin(theta), theta' = u, so u > 0 turns
left. A camera rotated by ``phi`` looks phi counter-clockwise of the heading. A
viewing angle ``alpha`` is measured counter-clockwise from the optical axis, so a
feature left of the image centre has alpha > 0. Features are points at the camera's
height (the paper's planar model); in the corridor model the walls are vertical
planes y = +R (left) and y = -R (right) and the robot's state is (y, theta): lateral
offset (positive = left of the centre line) and heading relative to the corridor.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from tauframe.core.types import CameraModel, FloatArray, WallFit

Field = Callable[[FloatArray], FloatArray]


# --- perception (eqs. 2-4) ---------------------------------------------------------


def heading_frame(x: float, y: float, theta: float, xf: float, yf: float) -> tuple[float, float]:
    """Feature position relative to the robot: (s ahead, d to the left)."""
    dx, dy = xf - x, yf - y
    c, s = math.cos(theta), math.sin(theta)
    return dx * c + dy * s, -dx * s + dy * c


def geometric_tau(x: float, y: float, theta: float, xf: float, yf: float, v: float) -> float:
    """Eq. 2: time until the feature crosses the plane through the robot normal to
    its heading, ((xf - x) cos theta + (yf - y) sin theta) / v.

    For a forward camera in straight motion this is what |r| / |dr/dt| measures for
    every feature, whatever its height: the image expands from the principal point
    and r / r' = Z / v with Z the depth along the heading.
    """
    return heading_frame(x, y, theta, xf, yf)[0] / v


def perceived_tau(
    x: float, y: float, theta: float, xf: float, yf: float, v: float, phi: float
) -> float:
    """Eq. 3: |r| / |dr/dt| of the feature's image in a camera rotated by ``phi``.

    In camera coordinates (X right, Z along the optical axis) the feature is at
    Z = s cos phi + d sin phi, X = s sin phi - d cos phi, and moves by
    (X', Z') = (-v sin phi, -v cos phi). The image coordinate x = f X / Z has
    x' = f v (X cos phi - Z sin phi) / Z^2 = -f v d / Z^2, hence
    tau = |x| / |x'| = |X| Z / (v |d|). It equals eq. 2 for phi = 0 and is infinite
    for a feature on the path (d = 0: it is the focus of expansion); NaN behind the
    camera (Z <= 0), where nothing is seen.
    """
    s, d = heading_frame(x, y, theta, xf, yf)
    return straight_line_tau(s, d, v, phi)


def straight_line_tau(s: float, d: float, v: float, phi: float) -> float:
    """Eq. 4, closed form along a straight line: a feature s ahead and d to the left
    (s = s0 - v t while driving straight) seen by a camera rotated by ``phi``:
    |s sin phi - d cos phi| (s cos phi + d sin phi) / (v |d|)."""
    z = s * math.cos(phi) + d * math.sin(phi)
    if z <= 0.0:
        return math.nan
    if d == 0.0:
        return math.inf
    return abs(s * math.sin(phi) - d * math.cos(phi)) * z / (v * abs(d))


def straight_line_tau_small_phi(s: float, d: float, v: float, phi: float) -> float:
    """Eq. 4 to first order in phi: s / v + phi (d^2 - s^2) / (v d).

    The rotation adds phi (d / v - v tau^2 / d) to the geometric tau = s / v: a small
    mounting error matters most for features far ahead (large tau) close to the
    path (small |d|). Valid while |s phi| < |d|, i.e. the image point stays on its
    side of the principal point.
    """
    return s / v + phi * (d * d - s * s) / (v * d)


# --- the corridor model -------------------------------------------------------------


def viewing_angle(x_px: float, camera: CameraModel) -> float:
    """Viewing angle (rad, > 0 left) of an image column."""
    return math.atan2(camera.cx - x_px, camera.fx)


def wall_tau(alpha: float, y: float, theta: float, half_width: float, v: float) -> float:
    """Tau of the wall point seen at viewing angle ``alpha`` by a forward camera.

    The ray at angle psi = theta + alpha meets the left wall (y = R) when sin psi > 0,
    the right wall (y = -R) when sin psi < 0, at range rho = (+-R - y) / sin psi; the
    point's depth along the heading is rho cos alpha, so (eq. 2)
    tau = (R - y) cos alpha / (v sin(theta + alpha)) on the left and
    tau = (R + y) cos alpha / (v sin(-theta - alpha)) on the right. Infinite for a ray
    down the corridor. Every point of a vertical wall in one image column has the same
    depth, so this is the tau of the whole column.
    """
    sp = math.sin(theta + alpha)
    if abs(sp) < 1e-12:
        return math.inf
    wall = half_width if sp > 0 else -half_width
    return (wall - y) / sp * math.cos(alpha) / v


def roi_tau(angles: Sequence[float], y: float, theta: float, half_width: float, v: float) -> float:
    """A ROI's reading in the model: the mean tau over its sampled columns (one column,
    the ROI's centre, is the paper's model; more model a mean over the ROI's width)."""
    values = [wall_tau(a, y, theta, half_width, v) for a in angles]
    return sum(values) / len(values)


def roi_wall(
    angles: Sequence[float], y: float, theta: float, half_width: float, v: float
) -> WallFit | None:
    """The plane fit a ROI's features give in the model (:mod:`tauframe.core.wallfit`):
    the wall its central column sees, y = +-R, is p X + q Y = 1 in the robot's frame
    with p = sin(theta) / (+-R - y), q = cos(theta) / (+-R - y), and the fit is
    1/tau = v p - v q xn. None for a ray down the corridor."""
    alpha = sum(angles) / len(angles)
    sp = math.sin(theta + alpha)
    if abs(sp) < 1e-12:
        return None
    d = (half_width if sp > 0 else -half_width) - y
    return WallFit(v * math.sin(theta) / d, -v * math.cos(theta) / d, -math.tan(alpha))


def cot(alpha: float) -> float:
    return 1.0 / math.tan(abs(alpha))


def balancing_jacobian(
    kf: float, km: float, alpha_f: float, alpha_m: float, half_width: float, v: float
) -> FloatArray:
    """Jacobian at the rest point (y, theta) = (0, 0) of tau balancing
    u = kf (tau_fl - tau_fr) + km (tau_l - tau_r), ROIs mirrored at +-alpha_f, +-alpha_m.

    From wall_tau: d tau_l / dy = -cot(a) / v, d tau_l / d theta = -R cot(a)^2 / v, and
    the opposite signs on the right, so
    J = [[0, v], [-(2 / v) (kf cot af + km cot am), -(2 R / v) (kf cot^2 af + km cot^2 am)]].
    """
    cf, cm = cot(alpha_f), cot(alpha_m)
    a = -(2.0 / v) * (kf * cf + km * cm)
    b = -(2.0 * half_width / v) * (kf * cf * cf + km * cm * cm)
    return np.array([[0.0, v], [a, b]])


def balancing_eigenvalues(
    kf: float, km: float, alpha_f: float, alpha_m: float, half_width: float, v: float
) -> tuple[complex, complex]:
    """Roots of lambda^2 + B lambda + C with B = (2R / v)(kf cot^2 af + km cot^2 am) and
    C = 2 (kf cot af + km cot am). The paper's printed form has k_f where k_m belongs
    (docs/control.md); this one agrees with the numerical Jacobian for kf != km."""
    return pairs_eigenvalues([(kf, alpha_f), (km, alpha_m)], half_width, v)


def pairs_eigenvalues(
    pairs: Sequence[tuple[float, float]],
    half_width: float,
    v: float,
    align_k: float = 0.0,
    heading_free: bool = False,
) -> tuple[complex, complex]:
    """The same for any number of mirrored pairs (k_i, +-alpha_i):
    B = (2R / v) sum k_i cot^2 a_i, C = 2 sum k_i cot a_i. ``align_k`` (the turn
    towards the walls' vanishing bearing, -theta) adds to B; ``heading_free`` (the
    taus taken parallel to their walls, ``tau_from: plane``) removes the pairs' share
    of B, so the offset's mode is no longer the ratio C / B fixed by the geometry."""
    big_b = 0.0 if heading_free else (2.0 * half_width / v) * sum(k * cot(a) ** 2 for k, a in pairs)
    big_c = 2.0 * sum(k * cot(a) for k, a in pairs)
    return _quadratic_roots(big_b + align_k, big_c)


def single_wall_rest(c: float, alpha: float, half_width: float, v: float, side: str) -> float:
    """Rest offset y* of u = +-k (tau(alpha) - c): the wall distance is c v tan|alpha|."""
    gap = c * v * math.tan(abs(alpha))
    return half_width - gap if side == "left" else -half_width + gap


def single_wall_jacobian(
    k: float,
    c: float,
    alpha: float,
    v: float,
    align_k: float = 0.0,
    heading_free: bool = False,
) -> FloatArray:
    """J = [[0, v], [-k f / v, -k f c - align_k]] with f = cot|alpha|, at the rest
    point, either side (the sign of the law mirrors the sign of the wall). With
    ``heading_free`` (``tau_from: plane``) the tau term sees the distance only, and its
    k f c share of the damping goes."""
    f = cot(alpha)
    damping = (0.0 if heading_free else k * f * c) + align_k
    return np.array([[0.0, v], [-k * f / v, -damping]])


def single_wall_eigenvalues(
    k: float, c: float, alpha: float, align_k: float = 0.0, heading_free: bool = False
) -> tuple[complex, complex]:
    """lambda = -k f c / 2 +- sqrt(k f (k f c^2 - 4)) / 2, f = cot|alpha| (the paper's
    form); complex, so the response oscillates, when k < 4 / (f c^2). Independent of
    the speed and the corridor width. ``align_k`` (the law's turn towards the wall's
    vanishing bearing, -theta) adds to the damping: lambda^2 + (k f c + align_k)
    lambda + k f. ``heading_free`` (the law's tau taken parallel to its wall, from
    the plane fit): lambda^2 + align_k lambda + k f, the distance held by the tau term
    and the heading by the bearing term alone."""
    f = cot(alpha)
    return _quadratic_roots((0.0 if heading_free else k * f * c) + align_k, k * f)


def _quadratic_roots(b: float, c: float) -> tuple[complex, complex]:
    """Roots of lambda^2 + b lambda + c, the smaller real part first."""
    root = complex(b * b - 4.0 * c) ** 0.5
    return (-b - root) / 2.0, (-b + root) / 2.0


def corridor_field(steer: Callable[[float, float], float], v: float) -> Field:
    """The Eulerian model (y, theta)' = (v sin theta, u(y, theta)) for a law that maps
    the state (through the readings it implies) to a turn rate."""

    def field(state: FloatArray) -> FloatArray:
        y, theta = float(state[0]), float(state[1])
        return np.array([v * math.sin(theta), steer(y, theta)])

    return field


def balancing_field(
    kf: float, km: float, alpha_f: float, alpha_m: float, half_width: float, v: float
) -> Field:
    """The nonlinear tau-balancing model with mirrored ROIs (no saturation)."""

    def steer(y: float, theta: float) -> float:
        def diff(a: float) -> float:
            return wall_tau(a, y, theta, half_width, v) - wall_tau(-a, y, theta, half_width, v)

        return kf * diff(abs(alpha_f)) + km * diff(abs(alpha_m))

    return corridor_field(steer, v)


def single_wall_field(
    k: float, c: float, alpha: float, half_width: float, v: float, side: str
) -> Field:
    """The nonlinear single-wall model: ROI at +|alpha| (left) or -|alpha| (right)."""
    sign, a = (1.0, abs(alpha)) if side == "left" else (-1.0, -abs(alpha))

    def steer(y: float, theta: float) -> float:
        return sign * k * (wall_tau(a, y, theta, half_width, v) - c)

    return corridor_field(steer, v)


# --- linearisation and simulation ----------------------------------------------------


@dataclass(frozen=True)
class Linearisation:
    """A rest point, the Jacobian there and its eigenvalues, with the verdicts."""

    rest: FloatArray
    jacobian: FloatArray
    eigenvalues: tuple[complex, ...]

    @property
    def stable(self) -> bool:
        return all(e.real < 0 for e in self.eigenvalues)

    @property
    def slowest(self) -> complex:
        """The mode that decays last (largest real part): what a response looks like."""
        return max(self.eigenvalues, key=lambda e: (e.real, abs(e.imag)))

    @property
    def oscillatory(self) -> bool:
        """The slowest mode is complex: an offset is crossed and crossed back. (A faster
        complex mode dies out first and shows as at most one wiggle.)"""
        e = self.slowest
        return abs(e.imag) > 1e-9 * max(abs(e), 1.0)

    @property
    def natural_frequency(self) -> float | None:
        """rad/s; sqrt of the product of the two eigenvalues (None if that is <= 0)."""
        prod = np.prod(np.array(self.eigenvalues)).real
        return math.sqrt(prod) if prod > 0 else None

    @property
    def damping_ratio(self) -> float | None:
        """zeta = -(sum of eigenvalues) / (2 omega_n): < 1 oscillates, >= 1 does not."""
        wn = self.natural_frequency
        if wn is None:
            return None
        return float(-sum(self.eigenvalues).real / (2.0 * wn))

    @property
    def period_s(self) -> float | None:
        return 2.0 * math.pi / abs(self.slowest.imag) if self.oscillatory else None

    @property
    def time_constant_s(self) -> float | None:
        """1 / |Re| of the slowest mode, the time an offset takes to shrink by e."""
        slowest = self.slowest.real
        return -1.0 / slowest if slowest < 0 else None


def numerical_jacobian(field: Field, x0: FloatArray, steps: FloatArray) -> FloatArray:
    """Central differences, one column per state variable."""
    n = len(x0)
    jac = np.zeros((n, n))
    for j in range(n):
        h = np.zeros(n)
        h[j] = steps[j]
        jac[:, j] = (field(x0 + h) - field(x0 - h)) / (2.0 * steps[j])
    return jac


def linearise(jacobian: FloatArray, rest: FloatArray) -> Linearisation:
    eig = sorted((complex(e) for e in np.linalg.eigvals(jacobian)), key=lambda e: (e.real, e.imag))
    return Linearisation(np.asarray(rest, float), np.asarray(jacobian, float), tuple(eig))


def sense_act_map(jacobian: FloatArray, sense_s: float, act_s: float, discard: float) -> FloatArray:
    """The linearised sense/act loop over one cycle: x(k+1) = M x(k), x = (y, theta)
    at the start of each sense window.

    With J = [[0, v], K] (K the law's gains on y and theta): sensing drives straight,
    x(t) = (y + v theta t, theta); the law sees the mean over the kept window
    [discard * S, S], x_bar = E x with E = [[1, v t_bar], [0, 1]] and
    t_bar = (1 + discard) S / 2 (a law linear in the readings of a mean is, to first
    order, the law of the mean state); u = K E x is then held for the act time A:
    M = [[1, v (S + A)], [0, 1]] + [v A^2 / 2, A]^T K E.
    Unlike the continuous model this sees the loop delay and the hold, which is what
    makes high heading gains weave: once |k_theta| A approaches 2, each act turn
    overshoots the heading it corrects.
    """
    v = float(jacobian[0, 1])
    gains = np.asarray(jacobian[1], float)
    s, a = sense_s, act_s
    t_bar = (1.0 + discard) * s / 2.0
    e = np.array([[1.0, v * t_bar], [0.0, 1.0]])
    drift = np.array([[1.0, v * (s + a)], [0.0, 1.0]])
    hold = np.array([[v * a * a / 2.0], [a]])
    out: FloatArray = drift + hold @ (gains @ e)[None, :]
    return out


def sampled_eigenvalues(step: FloatArray, period: float) -> tuple[complex, ...]:
    """Continuous-time equivalents log(mu) / period of the multipliers mu of a one-cycle
    map, so the verdicts of :class:`Linearisation` (stable: Re < 0; oscillatory:
    Im != 0, which includes a negative mu, a sign flip every cycle) carry over."""
    mus = np.linalg.eigvals(step)
    out = [complex(np.log(complex(mu) if abs(mu) > 1e-300 else 1e-300)) / period for mu in mus]
    return tuple(sorted(out, key=lambda e: (e.real, e.imag)))


def find_rest(steer: Callable[[float, float], float], half_width: float) -> float | None:
    """The offset y in (-R, R) where u(y, 0) = 0 (so theta = 0 is at rest too), by a
    scan for a sign change and bisection; None if the law has no rest point inside."""
    ys = np.linspace(-half_width, half_width, 401)[1:-1]
    us = [steer(float(y), 0.0) for y in ys]
    for i in range(len(ys) - 1):
        a, b, ua, ub = float(ys[i]), float(ys[i + 1]), us[i], us[i + 1]
        if not (math.isfinite(ua) and math.isfinite(ub)):
            continue
        if ua == 0.0:
            return a
        if ua * ub < 0.0:
            for _ in range(80):
                m = (a + b) / 2.0
                um = steer(m, 0.0)
                if ua * um <= 0.0:
                    b = m
                else:
                    a, ua = m, um
            return (a + b) / 2.0
    return None


def simulate(
    field: Field, x0: FloatArray, t_end: float, dt: float
) -> tuple[FloatArray, FloatArray]:
    """Classical Runge-Kutta 4: times and states (one row per time)."""
    n = round(t_end / dt)
    xs = np.zeros((n + 1, len(x0)))
    xs[0] = x0
    for i in range(n):
        x = xs[i]
        k1 = field(x)
        k2 = field(x + dt / 2 * k1)
        k3 = field(x + dt / 2 * k2)
        k4 = field(x + dt * k3)
        xs[i + 1] = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    times: FloatArray = np.arange(n + 1, dtype=np.float64) * dt
    return times, xs
