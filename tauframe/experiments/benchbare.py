"""The benchmark's bare loop: the perception step written without the framework.

Same OpenCV calls with the same parameters, same validity rules, same tau and ROI
arithmetic as the built-in stages, but on plain arrays: no stage objects, no
dataclasses, no protocol dispatch. It exists only as the yardstick for the
framework's overhead, so it covers the built-in stages whose calls it can repeat
(detectors orb/fast/shi_tomasi/grid, flow pyrlk/farneback, tau magnitude) and
raises :class:`BareUnsupported` for anything else.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from tauframe.core.types import FloatArray, Frame, Image

Rect = tuple[str, float, float, float, float]
Values = tuple[tuple[str, float | None, int], ...]


class BareUnsupported(Exception):
    """The config uses a stage the bare loop has no plain equivalent for."""


@dataclass(frozen=True)
class Result:
    ms: float
    redetected: bool
    n_tracks: int
    values: Values


def readings_agree(a: Sequence[Result], b: Sequence[Result], rel: float = 1e-9) -> bool:
    """Same tracks and the same ROI readings on every frame (to rounding)."""
    for ra, rb in zip(a, b, strict=True):
        if (ra.redetected, ra.n_tracks) != (rb.redetected, rb.n_tracks):
            return False
        for (na, va, ca), (nb, vb, cb) in zip(ra.values, rb.values, strict=True):
            if na != nb or ca != cb or (va is None) != (vb is None):
                return False
            if va is not None and vb is not None and not math.isclose(va, vb, rel_tol=rel):
                return False
    return True


def _mask_keep(pts: FloatArray, mask: Image | None, w: int, h: int) -> FloatArray:
    if len(pts) == 0:
        return pts
    ix, iy = np.rint(pts[:, 0]).astype(np.intp), np.rint(pts[:, 1]).astype(np.intp)
    ok = (ix >= 0) & (ix < w) & (iy >= 0) & (iy < h)
    if mask is not None:
        ok[ok] = mask[iy[ok], ix[ok]] != 0
    kept: FloatArray = pts[ok]
    return kept


def make_detect(c: Any) -> Callable[[Image, Image | None, int], FloatArray]:
    """The detector's OpenCV call, as a plain function (image, mask, n) -> (N, 2)."""
    if c.type == "orb":
        score = cv2.ORB_HARRIS_SCORE if c.score == "harris" else cv2.ORB_FAST_SCORE
        orb = cv2.ORB_create(
            nfeatures=500,
            scaleFactor=c.scale_factor,
            nlevels=c.n_levels,
            edgeThreshold=c.edge_threshold,
            fastThreshold=c.fast_threshold,
            patchSize=c.patch_size,
            scoreType=score,
        )

        def detect(img: Image, mask: Image | None, n: int) -> FloatArray:
            orb.setMaxFeatures(n)
            kps = orb.detect(img, mask)
            pts = np.asarray(cv2.KeyPoint_convert(kps), np.float64).reshape(-1, 2)
            return _mask_keep(pts, mask, img.shape[1], img.shape[0])[:n]

        return detect
    if c.type == "fast":
        kinds = {"5_8": 0, "7_12": 1, "9_16": 2}
        fast = cv2.FastFeatureDetector_create(
            c.fast_threshold, c.nonmax_suppression, kinds[c.neighbourhood]
        )

        def detect(img: Image, mask: Image | None, n: int) -> FloatArray:
            kps = fast.detect(img, mask)
            if len(kps) > n:
                resp = np.array([k.response for k in kps])
                kps = [kps[i] for i in np.argsort(-resp, kind="stable")[:n]]
            pts = np.asarray(cv2.KeyPoint_convert(kps), np.float64).reshape(-1, 2)
            return _mask_keep(pts, mask, img.shape[1], img.shape[0])[:n]

        return detect
    if c.type == "shi_tomasi":

        def detect(img: Image, mask: Image | None, n: int) -> FloatArray:
            got = cv2.goodFeaturesToTrack(
                img,
                maxCorners=n,
                qualityLevel=c.quality_level,
                minDistance=c.min_distance_px,
                mask=mask,
                blockSize=c.block_size,
                useHarrisDetector=c.use_harris,
                k=c.harris_k,
            )
            pts = np.zeros((0, 2)) if got is None else np.asarray(got, np.float64).reshape(-1, 2)
            return _mask_keep(pts, mask, img.shape[1], img.shape[0])[:n]

        return detect
    if c.type == "grid":

        def detect(img: Image, mask: Image | None, n: int) -> FloatArray:
            h, w = img.shape[:2]
            xs = np.arange(c.margin_px, w - c.margin_px, c.spacing_px)
            ys = np.arange(c.margin_px, h - c.margin_px, c.spacing_px)
            gx, gy = np.meshgrid(xs, ys)
            pts = _mask_keep(np.stack([gx.ravel(), gy.ravel()], axis=1), mask, w, h)
            if len(pts) > n:
                pts = pts[np.unique(np.linspace(0, len(pts) - 1, n).round().astype(np.intp))]
            return pts

        return detect
    raise BareUnsupported(f"detector {c.type!r} has no bare-loop equivalent")


def _bilinear(field: FloatArray, pts: FloatArray) -> FloatArray:
    h, w = field.shape[:2]
    x = np.clip(pts[:, 0], 0.0, w - 1.0)
    y = np.clip(pts[:, 1], 0.0, h - 1.0)
    x0 = np.minimum(x.astype(np.intp), w - 2)
    y0 = np.minimum(y.astype(np.intp), h - 2)
    fx, fy = (x - x0)[:, None], (y - y0)[:, None]
    top = field[y0, x0] * (1 - fx) + field[y0, x0 + 1] * fx
    bottom = field[y0 + 1, x0] * (1 - fx) + field[y0 + 1, x0 + 1] * fx
    out: FloatArray = (top * (1 - fy) + bottom * fy).astype(np.float64)
    return out


def make_track(c: Any) -> Callable[[Image, Image, FloatArray], tuple[FloatArray, Any]]:
    """The flow stage's OpenCV call(s): (prev, image, points) -> (points, valid)."""
    if c.type == "pyrlk":
        crit = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, c.max_iter, c.epsilon)
        kw = {
            "winSize": (c.win_size, c.win_size),
            "maxLevel": c.max_level,
            "criteria": crit,
            "minEigThreshold": c.min_eig_threshold,
        }
        fb = c.fb_max_px

        def track(prev: Image, img: Image, pts: FloatArray) -> tuple[FloatArray, Any]:
            p0 = pts.astype(np.float32).reshape(-1, 1, 2)
            p1, st, _ = cv2.calcOpticalFlowPyrLK(prev, img, p0, None, **kw)
            ok = st.reshape(-1) != 0
            if fb is not None:
                pb, st2, _ = cv2.calcOpticalFlowPyrLK(img, prev, p1, None, **kw)
                ok &= (st2.reshape(-1) != 0) & (np.abs(pb - p0).reshape(-1, 2).max(axis=1) < fb)
            return p1.reshape(-1, 2).astype(np.float64), ok

        return track
    if c.type == "farneback":
        flags = cv2.OPTFLOW_FARNEBACK_GAUSSIAN if c.gaussian else 0
        args = (c.pyr_scale, c.max_level + 1, c.win_size, c.max_iter, c.poly_n, c.poly_sigma, flags)

        def track(prev: Image, img: Image, pts: FloatArray) -> tuple[FloatArray, Any]:
            h, w = img.shape[:2]
            p1 = pts + _bilinear(cv2.calcOpticalFlowFarneback(prev, img, None, *args), pts)
            ok = (pts[:, 0] >= 0) & (pts[:, 0] <= w - 1) & (pts[:, 1] >= 0) & (pts[:, 1] <= h - 1)
            ok &= (p1[:, 0] >= 0) & (p1[:, 0] <= w - 1) & (p1[:, 1] >= 0) & (p1[:, 1] <= h - 1)
            if c.fb_max_px is not None:
                back = p1 + _bilinear(cv2.calcOpticalFlowFarneback(img, prev, None, *args), p1)
                ok &= np.abs(back - pts).max(axis=1) < c.fb_max_px
            return p1, ok

        return track
    raise BareUnsupported(f"flow {c.type!r} has no bare-loop equivalent")


def bare_loop(config: Any, frames: Sequence[Frame], rects: Sequence[Rect]) -> Iterator[Result]:
    """The whole perception step, one Result per frame as the caller iterates (so it
    can run in lock-step with the framework); unsupported stages raise here, at once."""
    if config.tau.type != "magnitude":
        raise BareUnsupported(f"tau {config.tau.type!r} has no bare-loop equivalent")
    return _frames(config, frames, rects, make_detect(config.detector), make_track(config.flow))


def _frames(
    config: Any,
    frames: Sequence[Frame],
    rects: Sequence[Rect],
    detect: Callable[[Image, Image | None, int], FloatArray],
    track: Callable[[Image, Image, FloatArray], tuple[FloatArray, Any]],
) -> Iterator[Result]:
    pol, tc, st = config.supervisor.redetect, config.tau, config.rois
    radius = max(1, round(pol.min_distance_px))
    cam = frames[0].camera
    pp = tc.centre == "principal_point"
    centre = np.array([cam.cx, cam.cy] if pp else [cam.width / 2, cam.height / 2])
    fx, fy, cx, cy = cam.fx, cam.fy, cam.cx, cam.cy
    prev: Image | None = None
    prev_t, pts, detected = 0.0, np.zeros((0, 2)), 0
    form = getattr(tc, "form", "forward")
    clock = time.perf_counter
    for frame in frames:
        img = frame.image
        start = clock()
        h, w = img.shape
        p0 = p1 = vel = np.zeros((0, 2))
        if prev is not None and len(pts):
            new, ok = track(prev, img, pts)
            ok &= (new[:, 0] >= 0) & (new[:, 0] < w) & (new[:, 1] >= 0) & (new[:, 1] < h)
            before, pts = pts, new[ok]
            dt = frame.t - prev_t
            if dt > 0:
                p0, p1 = before[ok], pts
                vel = (p1 - p0) / dt
        redetected = len(pts) == 0 or len(pts) < max(pol.min_tracks, pol.min_ratio * detected)
        if redetected:
            room = pol.max_features - len(pts)
            if room > 0:
                mask = None
                if pol.budgets or (len(pts) and pol.min_distance_px > 0):
                    mask = np.full((h, w), 255, np.uint8)
                    if pol.min_distance_px > 0:
                        for x, y in np.rint(pts).astype(np.int64).tolist():
                            cv2.circle(mask, (x, y), radius, 0, -1)
                if not pol.budgets:
                    pts = np.concatenate([pts, detect(img, mask, room)])
                else:
                    for b in pol.budgets:
                        x0, x1 = round(b.x0 * w), round(b.x1 * w)
                        y0, y1 = round(b.y0 * h), round(b.y1 * h)
                        ix, iy = np.rint(pts[:, 0]), np.rint(pts[:, 1])
                        have = int(((ix >= x0) & (ix < x1) & (iy >= y0) & (iy < y1)).sum())
                        want = min(b.n - have, room)
                        if want <= 0 or x1 <= x0 or y1 <= y0:
                            continue
                        band = np.zeros_like(mask)
                        band[y0:y1, x0:x1] = mask[y0:y1, x0:x1]  # type: ignore[index]
                        new = detect(img, band, want)
                        pts = np.concatenate([pts, new])
                        room -= len(new)
                        if pol.min_distance_px > 0:
                            for x, y in np.rint(new).astype(np.int64).tolist():
                                cv2.circle(mask, (x, y), radius, 0, -1)
            detected = len(pts)
        # tau: r from the centre (at p1, or at the interval's midpoint), rotational
        # flow (if derotating) evaluated at the midpoint, as tauframe.core.geometry does
        mid = (p0 + p1) / 2.0
        if tc.derotate and frame.omega is not None and len(p1):
            wx, wy, wz = (float(v) for v in frame.omega)
            x, y = (mid[:, 0] - cx) / fx, (mid[:, 1] - cy) / fy
            rot_u = (wx * x * y - wy * (1 + x * x) + wz * y) * fx
            rot_v = (wx * (1 + y * y) - wy * x * y - wz * x) * fy
            vel = vel - np.stack([rot_u, rot_v], axis=1)
        r = (mid if form == "midpoint" else p1) - centre
        speed = np.hypot(vel[:, 0], vel[:, 1])
        with np.errstate(divide="ignore", invalid="ignore"):
            tau = np.hypot(r[:, 0], r[:, 1]) / speed
        keep = np.isfinite(tau) & (speed > tc.min_flow_px_s) & (tau != 0)
        tau, tp = tau[keep], p1[keep]
        values = []
        for name, rx0, ry0, rx1, ry1 in rects:
            v = tau[(tp[:, 0] >= rx0) & (tp[:, 0] < rx1) & (tp[:, 1] >= ry0) & (tp[:, 1] < ry1)]
            n = len(v)
            value = None
            if n >= st.min_count:
                if st.statistic == "median":
                    value = float(np.median(v))
                elif st.statistic == "mean":
                    value = float(v.mean())
                else:
                    k = min(math.floor(st.trim * n), (n - 1) // 2)
                    kept = np.sort(v)[k : n - k]
                    value = float(kept.sum() / len(kept))
            values.append((name, value, n))
        ms = (clock() - start) * 1e3
        prev, prev_t = img, frame.t
        yield Result(ms, bool(redetected), len(pts), tuple(values))
