"""One robust tau per region of interest.

The trimmed mean divides by the number of values it keeps. The reference code
(``tau_filtering`` + ``tau_final_value``) cut int(0.15 n) values from each end and
then divided the kept sum by the untrimmed count n, which biases every ROI's tau
low by the trimmed fraction (about 30 % with its settings); the test suite pins
this. A region with fewer than ``min_count`` features has no value (None), never
a sentinel such as the reference's -1, which a steering law would read as a tau.

``estimator`` replaces the statistic in the ROIs it names (``estimator_rois``) by a
region-level value from the features' r and flow (:mod:`tauframe.core.regionfit`):
the core computes it because the ROI value is the core's, and the tau stages only
hand over what they already compute (``TauField.r``, ``TauField.flow``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from tauframe.config.settings import RoiStatistics
from tauframe.core.regionfit import divergence_tau, weighted_statistic
from tauframe.core.types import BoolArray, CameraModel, FloatArray, Roi, RoiReading, TauField
from tauframe.core.wallfit import fit_wall


def trimmed_mean(values: FloatArray, trim: float) -> float:
    """Mean of the values left after cutting ``floor(trim * n)`` from each end."""
    n = int(values.shape[0])
    if n == 0:
        return math.nan
    k = math.floor(trim * n)
    if 2 * k >= n:
        k = (n - 1) // 2
    kept = np.sort(values)[k : n - k]
    return float(kept.sum() / kept.shape[0])


def statistic(values: FloatArray, stats: RoiStatistics) -> float:
    if stats.statistic == "median":
        return float(np.median(values))
    if stats.statistic == "mean":
        return float(values.mean())
    return trimmed_mean(values, stats.trim)


def read_rois(
    field: TauField,
    regions: Sequence[Roi],
    stats: RoiStatistics,
    camera: CameraModel | None = None,
) -> dict[str, RoiReading]:
    """A reading per region; ``value`` is None when fewer than ``min_count`` features
    (or, with ``estimator: divergence``, when the region's flow does not expand). With
    the ``camera``, each reading with a value carries its features' plane fit
    (:mod:`tauframe.core.wallfit`)."""
    out: dict[str, RoiReading] = {}
    xn = None
    if camera is not None and len(field):
        # about the tau centre where the estimator gives it (the direction of travel)
        x = field.r[:, 0] if field.r is not None else field.points[:, 0] - camera.cx
        xn = x / camera.fx
    for roi in regions:
        inside = roi.contains(field.points) if len(field) else np.zeros(0, dtype=bool)
        finite = np.isfinite(field.tau)  # a third-party estimator may leak inf/nan
        sel = inside & finite if len(field) else finite
        count = int(sel.sum())
        value = (
            region_value(field, sel, stats, stats.estimator_for(roi.name))
            if count >= stats.min_count
            else None
        )
        wall = fit_wall(xn[sel], field.tau[sel]) if xn is not None and value is not None else None
        out[roi.name] = RoiReading(roi.name, value, count, wall)
    return out


def region_value(
    field: TauField, sel: BoolArray, stats: RoiStatistics, estimator: str
) -> float | None:
    """One region's value by ``estimator`` (:mod:`tauframe.core.regionfit`); the plain
    statistic where the field lacks the features' r and flow."""
    values = field.tau[sel]
    if estimator == "statistic" or field.r is None or field.flow is None:
        return statistic(values, stats)
    r, v = field.r[sel], field.flow[sel]
    if estimator == "divergence":
        return divergence_tau(r, v)
    weights = np.hypot(*(r if estimator == "radius_weighted" else v).T)
    value = weighted_statistic(values, weights, stats.statistic, stats.trim)
    return value if math.isfinite(value) else None


def plain(stats: RoiStatistics) -> RoiStatistics:
    """The same statistic without a region-level estimator: what a truth is read with
    (the ROI's true tau is the statistic of its features' true taus, whatever
    estimator reads the estimate)."""
    return stats.model_copy(update={"estimator": "statistic", "estimator_rois": None})


def truth_rois(
    points: FloatArray, tau_true: FloatArray, regions: Sequence[Roi], stats: RoiStatistics
) -> dict[str, float | None]:
    """The plain statistic over the true tau of the same features (for frames.csv)."""
    field = TauField(np.arange(len(points)), points, tau_true)
    return {name: r.value for name, r in read_rois(field, regions, plain(stats)).items()}
