"""One robust tau per region of interest.

The trimmed mean divides by the number of values it keeps. The reference code
(``tau_filtering`` + ``tau_final_value``) cut int(0.15 n) values from each end and
then divided the kept sum by the untrimmed count n, which biases every ROI's tau
low by the trimmed fraction (about 30 % with its settings); the test suite pins
this. A region with fewer than ``min_count`` features has no value (None), never
a sentinel such as the reference's -1, which a steering law would read as a tau.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from tauframe.config.settings import RoiStatistics
from tauframe.core.types import FloatArray, Roi, RoiReading, TauField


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
    field: TauField, regions: Sequence[Roi], stats: RoiStatistics
) -> dict[str, RoiReading]:
    """A reading per region; ``value`` is None when fewer than ``min_count`` features."""
    out: dict[str, RoiReading] = {}
    for roi in regions:
        values = field.tau[roi.contains(field.points)] if len(field) else field.tau
        values = values[np.isfinite(values)]  # a third-party estimator may leak inf/nan
        count = int(values.shape[0])
        value = statistic(values, stats) if count >= stats.min_count else None
        out[roi.name] = RoiReading(roi.name, value, count)
    return out


def truth_rois(
    points: FloatArray, tau_true: FloatArray, regions: Sequence[Roi], stats: RoiStatistics
) -> dict[str, float | None]:
    """The same statistic over the true tau of the same features (for frames.csv)."""
    field = TauField(np.arange(len(points)), points, tau_true)
    return {name: r.value for name, r in read_rois(field, regions, stats).items()}
