"""Region-level ROI values (``rois.estimator``): tau = 2 / div of a robust affine fit
and the weighted statistics, on flows with known answers; how read_rois picks them."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tauframe.config.settings import RoiStatistics
from tauframe.core.regionfit import affine_flow, divergence_tau, weighted_statistic
from tauframe.core.roistats import plain, read_rois, truth_rois
from tauframe.core.types import Roi, TauField


def expanding(
    tau: float, n: int = 60, noise: float = 0.0, outliers: float = 0.0, seed: int = 0
) -> tuple[np.ndarray, np.ndarray]:
    """r in a 100 px box about the FOE and the flow of a frontal plane at ``tau``: r / tau
    (px/s), plus Gaussian noise (px/s) and a fraction of random-flow outliers."""
    rng = np.random.default_rng(seed)
    r = rng.uniform(-50, 50, (n, 2))
    v = r / tau + rng.normal(0, noise, (n, 2))
    bad = rng.random(n) < outliers
    v[bad] = rng.normal(0, 60.0, (int(bad.sum()), 2))
    return r, v


def test_affine_fit_recovers_a_known_field() -> None:
    rng = np.random.default_rng(1)
    r = rng.uniform(-80, 80, (40, 2))
    a, B = np.array([3.0, -2.0]), np.array([[0.5, 0.1], [-0.2, 0.3]])
    fit = affine_flow(r, a + r @ B.T)
    assert fit is not None
    assert np.allclose(fit[0], a, atol=1e-9) and np.allclose(fit[1], B, atol=1e-12)


@pytest.mark.parametrize("tau", [0.8, 2.0, 10.0])
def test_divergence_of_a_frontal_plane_is_two_over_tau(tau: float) -> None:
    r, v = expanding(tau)
    got = divergence_tau(r, v)
    assert got == pytest.approx(tau, rel=1e-9)
    # the centre r is measured from does not matter: a shifts, B does not
    assert divergence_tau(r + np.array([25.0, -15.0]), v) == pytest.approx(tau, rel=1e-9)


def test_divergence_is_robust_to_noise_and_outliers() -> None:
    """2 px/s noise (flows up to 35 px/s) and 20 % outliers: within 5 % with the Huber
    weights; plain least squares (one iteration) is much further off."""
    r, v = expanding(2.0, n=200, noise=2.0, outliers=0.2, seed=4)
    robust = divergence_tau(r, v)
    fit = affine_flow(r, v, iterations=1)
    assert robust is not None and fit is not None
    assert abs(robust / 2.0 - 1) < 0.05
    assert abs(2.0 / float(np.trace(fit[1])) / 2.0 - 1) > 2 * abs(robust / 2.0 - 1)


def test_divergence_ignores_rotation_about_the_axis_and_shear() -> None:
    r, v = expanding(3.0)
    wz = 0.4  # roll: v += wz * (y, -x), pure curl
    shear = np.column_stack([0.2 * r[:, 1], 0.2 * r[:, 0]])  # deformation, no divergence
    got = divergence_tau(r, v + wz * np.column_stack([r[:, 1], -r[:, 0]]) + shear)
    assert got == pytest.approx(3.0, rel=1e-9)


def test_no_expansion_or_no_geometry_gives_no_value() -> None:
    r, v = expanding(2.0)
    assert divergence_tau(r, -v) is None  # contracting: the camera recedes
    assert divergence_tau(r, np.zeros_like(v)) is None  # no translation
    assert divergence_tau(r[:3], v[:3]) is None  # fewer than 4 points
    line = np.column_stack([np.linspace(-50, 50, 20), np.zeros(20)])
    assert divergence_tau(line, line / 2.0) is None  # collinear: B not determined


def test_weighted_statistics() -> None:
    x = np.array([1.0, 2.0, 3.0, 10.0])
    w = np.array([1.0, 1.0, 1.0, 1.0])
    assert weighted_statistic(x, w, "mean", 0.0) == pytest.approx(4.0)
    assert weighted_statistic(x, np.array([0.0, 0.0, 1.0, 3.0]), "mean", 0.0) == 8.25
    assert weighted_statistic(x, np.array([0.0, 0.0, 1.0, 3.0]), "median", 0.0) > 3.0
    # trimming 25 % by weight cuts the lightest-end value and the heaviest-end value
    assert weighted_statistic(x, w, "trimmed_mean", 0.25) == pytest.approx(2.5)
    assert math.isnan(weighted_statistic(x, np.zeros(4), "mean", 0.0))


def field_of(r: np.ndarray, v: np.ndarray, tau: np.ndarray, offset: float = 300.0) -> TauField:
    pts = r + offset
    return TauField(np.arange(len(r)), pts, tau, 0, 0, r, v)


def test_read_rois_uses_the_estimator_in_the_rois_it_names() -> None:
    """Per-feature taus biased low near the centre (what noise does to |r| / |v|) but a
    clean flow: the divergence reads the true 2 s in ``c``; ``l`` keeps the statistic."""
    r, v = expanding(2.0, n=80)
    tau = 2.0 * np.minimum(1.0, np.hypot(*r.T) / 60.0)  # low where |r| is small
    field = field_of(r, v, tau)
    rois = [Roi("c", 250, 250, 350, 350), Roi("l", 0, 0, 300, 600)]
    stats = RoiStatistics(estimator="divergence", estimator_rois=("c",), min_count=5)
    got = read_rois(field, rois, stats)
    assert got["c"].value == pytest.approx(2.0, rel=1e-9) and got["c"].count == 80
    statistic = read_rois(field, rois, RoiStatistics(min_count=5))
    assert got["l"].value == statistic["l"].value
    assert statistic["c"].value is not None and statistic["c"].value < 1.7
    # |r| weights count the features near the centre (the low ones) least
    weighted = read_rois(field, rois, RoiStatistics(estimator="radius_weighted", min_count=5))
    assert statistic["c"].value < weighted["c"].value <= 2.0  # type: ignore[operator]
    # a field without r and flow (a third-party estimator) gets the statistic
    bare = TauField(field.ids, field.points, field.tau)
    assert read_rois(bare, rois, stats)["c"].value == statistic["c"].value
    # the truth is always the plain statistic
    assert plain(stats).estimator == "statistic" and plain(stats).estimator_rois is None
    assert truth_rois(field.points, field.tau, rois, stats)["c"] == statistic["c"].value


def test_roi_estimator_config_is_checked() -> None:
    from pydantic import ValidationError

    with pytest.raises(ValidationError):
        RoiStatistics(estimator="curl")  # type: ignore[arg-type]
    assert RoiStatistics().estimator_for("c") == "statistic"  # the old behaviour
    s = RoiStatistics(estimator="divergence", estimator_rois=("c",))
    assert s.estimator_for("c") == "divergence" and s.estimator_for("l") == "statistic"
