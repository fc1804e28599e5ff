"""The plane fit of a region's taus (tauframe.core.wallfit) and the rules that use it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tauframe.config.settings import Classify
from tauframe.core.classify import classify
from tauframe.core.direction import open_side
from tauframe.core.types import RoiReading, WallFit
from tauframe.core.wallfit import fit_wall, parallel_tau, wall_bearing, wall_side

CFG = Classify(left=["fl", "l"], right=["fr", "r"], centre="c")


def wall_taus(xn: np.ndarray, yaw: float, offset: float, speed: float) -> np.ndarray:
    """The true tau at normalised image x ``xn`` of a wall along the world x axis at
    lateral ``offset`` (m, left positive) from a camera yawed by ``yaw`` (left)."""
    beta = np.arctan(-xn)  # bearing, left positive
    phi = yaw + beta  # the ray's world direction
    t = offset / np.sin(phi)  # range along the ray to the wall y = offset
    tau: np.ndarray = t * np.cos(beta) / speed  # along-axis distance over speed
    return tau


def test_wallfit_recovers_side_and_vanishing_bearing() -> None:
    rng = np.random.default_rng(3)
    xn = np.linspace(0.06, 0.34, 40)  # the right ROIs only
    tau = wall_taus(xn, yaw=0.33, offset=0.6, speed=0.5)  # yawed at a wall on the left
    assert np.all(tau > 0)
    noisy = tau * (1.0 + 0.15 * rng.standard_normal(len(xn)))
    fit = fit_wall(xn, noisy)
    assert fit is not None
    assert fit.side == 1.0  # left, though every feature is right of centre
    assert fit.bearing == pytest.approx(-0.33, abs=0.06)  # turn right to run parallel
    assert fit.distance(0.5) == pytest.approx(0.6, rel=0.3)


def test_wallfit_parallel_wall_on_the_right_vanishes_ahead() -> None:
    xn = np.linspace(0.2, 0.8, 30)
    fit = fit_wall(xn, wall_taus(xn, yaw=0.0, offset=-1.5, speed=1.0))
    assert fit is not None
    assert fit.side == -1.0
    assert fit.bearing == pytest.approx(0.0, abs=1e-6)
    assert fit.distance(1.0) == pytest.approx(1.5, rel=1e-6)


@pytest.mark.parametrize("yaw", [-0.3, 0.0, 0.15, 0.3])
def test_parallel_tau_is_the_heading_free_distance(yaw: float) -> None:
    # fl of paper5 (normalised x about -0.71): a left wall 0.8 m away at 1 m/s
    xn = np.linspace(-0.9, -0.5, 30)
    tau = wall_taus(xn, yaw=yaw, offset=0.8, speed=1.0)
    fit = fit_wall(xn, tau)
    assert fit is not None and fit.side == 1.0
    assert fit.x == pytest.approx(-0.7)  # where the region saw the wall
    value = float(np.median(tau))  # the region's value, at its median x
    par = parallel_tau(fit, value)
    assert par == pytest.approx(0.8 / (1.0 * 0.7), rel=1e-3)  # d / (v |x|), any yaw
    if yaw != 0.0:  # the value itself mixes in the heading: nearer yawed at the wall
        assert (value < par) is (yaw > 0.0)
        assert value != pytest.approx(par, rel=0.05)


def test_parallel_tau_refuses_a_value_off_the_fitted_line() -> None:
    # without the features' position (an older log), it is where the line gives the value
    fit = WallFit(a=0.0, b=-1.0 / 0.8)  # a parallel left wall, 0.8 m at 1 m/s
    assert parallel_tau(fit, 1.0) == pytest.approx(1.0)
    yawed = WallFit(a=0.5, b=-1.0)  # yawed at it: 1/tau = 0.5 straight ahead
    assert parallel_tau(yawed, 1.0 / 0.5) is None  # a value at x = 0: no position
    # near the vanishing point parallel it would be ~10 times farther: fit and value
    # disagree, so no heading-free tau
    assert parallel_tau(yawed, 1.0 / 0.55) is None
    assert parallel_tau(fit, -1.0) is None
    # with it, the distance comes from the fit alone; a value 3 x off the line is refused
    placed = WallFit(a=0.0, b=-1.0 / 0.8, x=-0.7)
    assert parallel_tau(placed, 0.8 / 0.7 * 1.5) == pytest.approx(0.8 / 0.7)
    assert parallel_tau(placed, 0.8 / 0.7 * 4.0) is None


def test_wallfit_needs_features_spread_in_x() -> None:
    xn = np.full(20, 0.3) + np.linspace(0, 0.01, 20)
    assert fit_wall(xn, np.full(20, 5.0)) is None
    assert fit_wall(np.array([0.1, 0.2, 0.3]), np.array([1.0, 2.0, 3.0])) is None


def test_wallfit_outliers_do_not_flip_the_side() -> None:
    xn = np.linspace(-0.8, -0.2, 30)  # a left wall, parallel, 1.2 m
    tau = wall_taus(xn, 0.0, 1.2, 1.0)
    tau[::6] = 0.2  # five gross outliers (tracks on the floor near the camera)
    fit = fit_wall(xn, tau)
    assert fit is not None and fit.side == 1.0
    assert abs(fit.bearing) < 0.1


def reading(name: str, tau: float | None, wall: WallFit | None, count: int = 40) -> RoiReading:
    return RoiReading(name, tau, count if tau is not None else 0, wall)


def yawed_at_left_wall() -> dict[str, RoiReading]:
    """Only the inner right ROI reads: the far part of a left wall, vanishing 0.33 rad
    to the right (yaw 0.33 at it, 0.6 m away, 0.5 m/s)."""
    xn = np.linspace(0.06, 0.34, 40)
    fit = fit_wall(xn, wall_taus(xn, 0.33, 0.6, 0.5))
    return {
        "fl": reading("fl", None, None),
        "l": reading("l", None, None),
        "c": reading("c", None, None),
        "r": reading("r", 8.0, fit),
        "fr": reading("fr", None, None),
    }


def test_classify_one_sided_view_takes_the_side_from_the_plane_fit() -> None:
    readings = yawed_at_left_wall()
    assert classify(readings, CFG) == "wall_left"
    plain = {n: RoiReading(n, r.value, r.count) for n, r in readings.items()}
    assert classify(plain, CFG) == "wall_right"  # without fits: the ROI's side


def test_classify_centre_only_view_with_a_fit_is_a_wall() -> None:
    xn = np.linspace(-0.05, 0.05, 30)
    fit = fit_wall(xn + 0.0, wall_taus(xn, 0.16, 0.45, 0.5))
    assert fit is not None
    readings = {n: reading(n, None, None) for n in ("fl", "l", "r", "fr")}
    readings["c"] = reading("c", 6.0, fit)
    assert classify(readings, CFG) == "wall_left"
    readings["c"] = reading("c", 6.0, None)
    assert classify(readings, CFG) == "blind"


def test_wall_side_needs_a_clear_majority() -> None:
    left, right = WallFit(0.0, -1.0), WallFit(0.0, 1.0)
    readings = {"l": reading("l", 3.0, left, 30), "r": reading("r", 3.0, right, 20)}
    assert wall_side(readings) is None  # 60 % is no majority
    readings["r"] = reading("r", 3.0, right, 5)
    assert wall_side(readings) == 1.0
    assert wall_side(readings, ["r"]) == -1.0
    ahead = {"c": reading("c", 2.0, WallFit(1.0, 0.01))}  # vanishes at 89 deg: ahead
    assert wall_side(ahead) is None


def test_wall_bearing_is_the_count_weighted_median_of_that_side() -> None:
    readings = {
        "fl": reading("fl", 3.0, WallFit(0.1, -1.0), 10),  # bearing atan(-0.1)
        "l": reading("l", 3.0, WallFit(0.3, -1.0), 30),  # atan(-0.3)
        "r": reading("r", 3.0, WallFit(0.5, 1.0), 30),  # the right wall: not counted
    }
    assert wall_bearing(readings, 1.0) == pytest.approx(math.atan(-0.3))
    assert wall_bearing(readings, -1.0) == pytest.approx(math.atan(0.5))
    # no side: every fit, weighted alike (30 + 10 of 70 reach the median at atan(-0.1))
    assert wall_bearing(readings, None) == pytest.approx(math.atan(-0.1))
    assert wall_bearing({}, 1.0) is None


def test_open_side_turns_away_from_the_fitted_wall() -> None:
    readings = yawed_at_left_wall()
    assert open_side(readings, CFG, None) == -1.0  # right: away from the left wall
    plain = {n: RoiReading(n, r.value, r.count) for n, r in readings.items()}
    assert open_side(plain, CFG, None) == 1.0  # the empty side, without the fit


def test_classify_both_sides_reading_one_wall_is_that_wall() -> None:
    # yawed 0.33 rad at a left wall 0.6 m away: its near part in fl, its far part in r
    fl_x, r_x = np.linspace(-0.9, -0.5, 30), np.linspace(0.06, 0.3, 40)
    near = fit_wall(fl_x, wall_taus(fl_x, 0.33, 0.6, 0.5))
    far = fit_wall(r_x, wall_taus(r_x, 0.33, 0.6, 0.5))
    assert near is not None and far is not None and near.side == far.side == 1.0
    readings = {
        "fl": reading("fl", 1.0, near, 20),
        "l": reading("l", None, None),
        "c": reading("c", None, None),
        "r": reading("r", 7.0, far, 60),
        "fr": reading("fr", None, None),
    }
    assert classify(readings, CFG) == "wall_left"
    # a corridor: the right ROIs' fit on the right wall
    right_x = np.linspace(0.3, 0.8, 30)
    own = fit_wall(right_x, wall_taus(right_x, 0.0, -1.5, 1.0))
    readings["r"] = reading("r", 3.0, own, 40)
    assert classify(readings, CFG) == "corridor"
    # the right ROIs' fit on the left wall, but not vanishing across: not believed
    readings["r"] = reading("r", 7.0, WallFit(0.0, -1.0), 60)
    assert classify(readings, CFG) == "corridor"
