"""Region-level tau: from the divergence of the region's flow, or a weighted statistic.

Near the focus of expansion (FOE) r is small, so a per-feature tau = |r| / |dr/dt|
divides two small numbers: a pixel of centre error or tracking noise moves it a lot
(the centre ROI). Two estimators use the region's flow instead:

- **divergence.** Fit an affine field v = a + B r (u = a + b x + c y,
  v = d + e x + f y) to the region's (derotated) flow, robustly (iteratively
  reweighted least squares with Huber weights on the residual's length). For a
  camera approaching a frontal plane at time-to-contact tau, the flow about the FOE
  is v = r / tau, so b = f = 1 / tau and div = b + f = 2 / tau: tau = 2 / div (what
  Paparazzi's optical-flow module uses). The relation holds for the fit's B whatever
  the origin of r (the constant term a absorbs a centre offset), so an FOE error
  does not bias it; a surface slanted across the region adds (p - p_foe) . grad(1/Z)
  times the speed to div, which is small near the FOE, which is where it is meant to
  be used. Rotation about the optical axis adds curl, not divergence; pitch and yaw
  add 3 (y wx - x wy) / f, zero at the principal point. On a scene of varying depth
  the least-squares 1/tau is a mean of the features' 1/tau weighted by |r|^2, so it
  reads the near surfaces (lower tau) more than a median of taus does.
- **weighted statistics.** The ROI statistic with each feature weighted by |r|
  (``radius``) or by its flow speed (``flow``), so the features closest to the FOE,
  whose tau is the least certain, count least.

Both need the features' r and flow (``TauField.r``, ``TauField.flow``); a field
without them (a third-party estimator) gets the plain statistic.
"""

from __future__ import annotations

import math

import numpy as np

from tauframe.core.types import FloatArray


def affine_flow(
    r: FloatArray, v: FloatArray, huber_k: float = 1.345, iterations: int = 10
) -> tuple[FloatArray, FloatArray] | None:
    """The affine field v = a + B r fitted robustly to flow ``v`` (N, 2) at ``r`` (N, 2):
    ``(a, B)`` with B = [[b, c], [e, f]], or None when the points cannot fix it (fewer
    than 4, or all on a line). Huber weights min(1, k sigma / |residual|), sigma the
    residuals' robust spread, refreshed ``iterations`` times."""
    n = len(r)
    if n < 4:
        return None
    centre = r.mean(axis=0)
    scale = float(np.sqrt(((r - centre) ** 2).sum(axis=1).mean()))
    if not math.isfinite(scale) or scale < 1e-9:
        return None
    X = np.column_stack([np.ones(n), (r - centre) / scale])
    if np.linalg.cond(X) > 1e6:
        return None  # collinear points: B is not determined
    w = np.ones(n)
    theta = np.zeros((3, 2))
    for _ in range(iterations):
        sw = np.sqrt(w)[:, None]
        theta = np.linalg.lstsq(X * sw, v * sw, rcond=None)[0]
        e = np.linalg.norm(v - X @ theta, axis=1)
        sigma = max(1.4826 * float(np.median(e)), 1e-9)
        with np.errstate(divide="ignore"):
            w = np.minimum(1.0, huber_k * sigma / e)
    B: FloatArray = theta[1:, :].T / scale
    a: FloatArray = theta[0] - B @ centre
    return a, B


def divergence_tau(r: FloatArray, v: FloatArray) -> float | None:
    """tau = 2 / div of the robust affine fit (a frontal surface approached along the
    FOE's ray); None when the fit is not determined or div <= 0 (no expansion: the
    camera recedes or does not translate), never a negative or infinite tau."""
    fit = affine_flow(r, v)
    if fit is None:
        return None
    div = float(np.trace(fit[1]))
    return 2.0 / div if math.isfinite(div) and div > 0 else None


def weighted_statistic(values: FloatArray, weights: FloatArray, kind: str, trim: float) -> float:
    """The weighted ``mean``, ``median`` or ``trimmed_mean`` (the values whose weighted
    cumulative share, taken at their middle, lies in [trim, 1 - trim], weighted mean)."""
    w = np.maximum(weights, 0.0)
    if not len(values) or float(w.sum()) <= 0:
        return math.nan
    order = np.argsort(values)
    x, w = values[order], w[order]
    mid = (np.cumsum(w) - w / 2.0) / float(w.sum())
    if kind == "mean":
        return float((x * w).sum() / w.sum())
    if kind == "median":
        return float(np.interp(0.5, mid, x))
    kept = (mid >= trim) & (mid <= 1.0 - trim)
    if not kept.any():
        return float(np.interp(0.5, mid, x))
    return float((x[kept] * w[kept]).sum() / w[kept].sum())
