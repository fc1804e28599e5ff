"""Per-ROI statistics, and the reference code's trimmed-mean bug pinned."""

from __future__ import annotations

import numpy as np
import pytest

from tauframe.config.settings import RoiStatistics
from tauframe.core.roistats import read_rois, statistic, trimmed_mean, truth_rois
from tauframe.core.types import Roi, TauField


def reference_tau(values: np.ndarray, trim: float = 0.15) -> float:
    """The reference code (tau_filtering + tau_final_value): cut int(trim n) from each
    end of the sorted values, then divide the kept sum by the *untrimmed* count."""
    jump = int(trim * values.size)
    kept = np.sort(values)[jump : values.size - jump]
    return float(np.sum(kept) / values.size)


def test_trimmed_mean_equals_mean_of_kept_values_not_the_reference() -> None:
    rng = np.random.default_rng(3)
    values = rng.lognormal(1.0, 0.5, 200)
    kept = np.sort(values)[30:170]  # floor(0.15 * 200) = 30 from each end
    ours = trimmed_mean(values, 0.15)
    assert ours == pytest.approx(kept.mean(), rel=1e-12)
    # the reference divides by 200 instead of 140: 140 / 200 = 0.7, i.e. 30 % low
    assert reference_tau(values) / ours == pytest.approx(0.7, rel=1e-12)


def test_trimmed_mean_is_robust_to_outliers() -> None:
    values = np.array([2.0] * 18 + [1e6, -1e6])
    assert trimmed_mean(values, 0.1) == pytest.approx(2.0)
    assert trimmed_mean(values, 0.0) == pytest.approx(values.mean())


def test_trimmed_mean_of_few_values_keeps_at_least_one() -> None:
    assert trimmed_mean(np.array([5.0]), 0.45) == 5.0
    assert trimmed_mean(np.array([1.0, 2.0, 9.0]), 0.4) == 2.0  # floor(1.2) = 1 cut
    assert np.isnan(trimmed_mean(np.zeros(0), 0.2))


def test_statistic_median_and_mean() -> None:
    values = np.array([1.0, 2.0, 3.0, 10.0])
    assert statistic(values, RoiStatistics(statistic="median")) == 2.5
    assert statistic(values, RoiStatistics(statistic="mean")) == 4.0
    assert statistic(values, RoiStatistics(statistic="trimmed_mean", trim=0.25)) == 2.5


def field(points: list[tuple[float, float]], tau: list[float]) -> TauField:
    return TauField(np.arange(len(tau)), np.array(points, float).reshape(-1, 2), np.array(tau))


def test_read_rois_min_count_gives_none_never_minus_one() -> None:
    left, right = Roi("l", 0, 0, 50, 100), Roi("r", 50, 0, 100, 100)
    f = field([(10, 10), (20, 20), (30, 30), (60, 10)], [1.0, 2.0, 3.0, 4.0])
    out = read_rois(f, [left, right], RoiStatistics(statistic="mean", min_count=2))
    assert (out["l"].value, out["l"].count) == (2.0, 3)
    assert (out["r"].value, out["r"].count) == (None, 1)


def test_read_rois_empty_field_and_nonfinite_values() -> None:
    roi = Roi("c", 0, 0, 100, 100)
    empty = read_rois(field([], []), [roi], RoiStatistics(min_count=1))
    assert (empty["c"].value, empty["c"].count) == (None, 0)
    f = field([(1, 1), (2, 2), (3, 3)], [2.0, float("inf"), float("nan")])
    out = read_rois(f, [roi], RoiStatistics(statistic="mean", min_count=1))
    assert (out["c"].value, out["c"].count) == (2.0, 1)


def test_read_rois_counts_a_feature_in_every_overlapping_region() -> None:
    a, b = Roi("a", 0, 0, 60, 100), Roi("b", 40, 0, 100, 100)
    out = read_rois(field([(50, 50)], [3.0]), [a, b], RoiStatistics(min_count=1))
    assert out["a"].value == out["b"].value == 3.0


def test_truth_rois_applies_the_same_statistic() -> None:
    roi = Roi("c", 0, 0, 100, 100)
    pts = np.array([[1.0, 1.0], [2.0, 2.0], [3.0, 3.0]])
    got = truth_rois(pts, np.array([1.0, 2.0, 30.0]), [roi], RoiStatistics(statistic="median"))
    assert got == {"c": None}  # min_count 10 by default
    got = truth_rois(pts, np.array([1.0, 2.0, 30.0]), [roi], RoiStatistics(min_count=3))
    assert got == {"c": pytest.approx(11.0)}  # 3 values, trim 0.15 cuts none


def test_roi_statistics_rejects_trimming_everything() -> None:
    with pytest.raises(ValueError, match="trim"):
        RoiStatistics(trim=0.5)
    with pytest.raises(ValueError, match="min_count"):
        RoiStatistics(min_count=0)
