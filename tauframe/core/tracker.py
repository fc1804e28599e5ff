"""Feature tracking with re-detection: one detector and one flow stage, glued.

The order within a frame is what fixes the reference code's re-detection bug:
first the tracks that existed in the previous frame are moved into this frame, and
only then, if too few survived, new features are detected *in this frame*. A new
feature therefore gets its first flow from this frame to the next one, never from
the previous image it was not found in.

Budgets and the distance to live tracks reach the detector only through its mask,
so every detector, third-party ones included, honours them; the tracker filters
what comes back through the same mask rather than trusting it.
"""

from __future__ import annotations

import cv2
import numpy as np

from tauframe.config.settings import Budget, Redetect
from tauframe.core.stages import Detector, FlowEstimator
from tauframe.core.types import BoolArray, FloatArray, Flow, Frame, Image, IntArray, Tracks
from tauframe.errors import PluginError


def allowed(points: FloatArray, mask: Image | None, shape: tuple[int, ...]) -> FloatArray:
    """Finite points inside the image whose nearest pixel is nonzero in ``mask``."""
    if len(points) == 0:
        return points
    h, w = shape[:2]
    finite = np.isfinite(points).all(axis=1)
    ix = np.where(finite, np.rint(np.nan_to_num(points[:, 0])), -1).astype(np.intp)
    iy = np.where(finite, np.rint(np.nan_to_num(points[:, 1])), -1).astype(np.intp)
    ok = (ix >= 0) & (ix < w) & (iy >= 0) & (iy < h)
    if mask is not None:
        ok[ok] = mask[iy[ok], ix[ok]] != 0
    kept: FloatArray = points[ok]
    return kept


def band_bounds(budget: Budget, width: int, height: int) -> tuple[int, int, int, int]:
    """Pixel bounds [x0, x1) x [y0, y1) of a normalised band."""
    return (
        round(budget.x0 * width),
        round(budget.x1 * width),
        round(budget.y0 * height),
        round(budget.y1 * height),
    )


def in_band(points: FloatArray, bounds: tuple[int, int, int, int]) -> BoolArray:
    """Membership by nearest pixel, the rule the mask applies to new features."""
    x0, x1, y0, y1 = bounds
    ix, iy = np.rint(points[:, 0]), np.rint(points[:, 1])
    inside: BoolArray = (ix >= x0) & (ix < x1) & (iy >= y0) & (iy < y1)
    return inside


class Tracker:
    def __init__(self, detector: Detector, flow: FlowEstimator, policy: Redetect) -> None:
        self.detector = detector
        self.flow = flow
        self.policy = policy
        self._prev: Image | None = None
        self._prev_t = 0.0
        self._tracks = _no_tracks()
        self._next_id = 0
        self._detected = 0  # tracks right after the last (re-)detection
        self._radius = max(1, round(policy.min_distance_px))

    @property
    def tracks(self) -> Tracks:
        return self._tracks

    def step(self, frame: Frame) -> tuple[Flow, bool]:
        """Track into ``frame``; returns the flow and whether features were re-detected.

        Velocities divide by the timestamps' difference, never by a frame rate; a
        frame not later than the previous one moves the tracks but yields no flow.
        """
        image = frame.image
        tracks = self._tracks
        flow = Flow.empty()
        if self._prev is not None and len(tracks):
            if self._prev.shape != image.shape:
                tracks = _no_tracks()
            else:
                moved, valid = self.flow.track(self._prev, image, tracks.points)
                new_pts = np.asarray(moved, dtype=np.float64)
                keep = self._survivors(new_pts, valid, len(tracks), image.shape)
                ids, p0, p1 = tracks.ids[keep], tracks.points[keep], new_pts[keep]
                dt = frame.t - self._prev_t
                if dt > 0:
                    flow = Flow(ids, p0, p1, (p1 - p0) / dt, np.ones(len(ids), bool), dt)
                tracks = Tracks(ids, p1, tracks.ages[keep] + 1)
        redetected = False
        if self._needs_detection(len(tracks)):
            tracks = self._redetect(image, tracks)
            redetected = True
        self._tracks = tracks
        self._prev = image
        self._prev_t = frame.t
        return flow, redetected

    def _survivors(
        self, new_pts: FloatArray, valid: BoolArray, n: int, shape: tuple[int, ...]
    ) -> IntArray:
        """Indices of the tracks the flow kept inside the image."""
        valid = np.asarray(valid)
        if new_pts.shape != (n, 2) or valid.shape != (n,):
            name = getattr(self.flow, "name", type(self.flow).__name__)
            raise PluginError(
                f"flow {name!r}: track() returned points {new_pts.shape} and"
                f" valid {valid.shape} for {n} points; expected ({n}, 2) and ({n},)"
            )
        h, w = shape[:2]
        x, y = new_pts[:, 0], new_pts[:, 1]  # NaN compares False: dropped
        ok = valid.astype(bool) & (x >= 0) & (x < w) & (y >= 0) & (y < h)
        keep: IntArray = np.flatnonzero(ok)
        return keep

    def _needs_detection(self, live: int) -> bool:
        p = self.policy
        threshold = max(p.min_tracks, p.min_ratio * self._detected)
        return live == 0 or live < threshold

    def distance_mask(self, shape: tuple[int, ...], points: FloatArray) -> Image:
        """255 everywhere except a disc of ``min_distance_px`` around each point.

        One cv2.circle per point: 0.3 ms for 300 points at 640x480, cheaper than an
        erosion or a distance transform of the whole image (0.6 ms, 3.5 ms).
        """
        mask = np.full(shape[:2], 255, np.uint8)
        self._blank(mask, points)
        return mask

    def _blank(self, mask: Image, points: FloatArray) -> None:
        if self.policy.min_distance_px <= 0:
            return
        r = self._radius
        for x, y in np.rint(points).astype(np.int64).tolist():
            cv2.circle(mask, (x, y), r, 0, -1)

    def _detect(self, image: Image, mask: Image | None, want: int) -> FloatArray:
        raw = np.asarray(self.detector.detect(image, mask, want), dtype=np.float64)
        kept: FloatArray = allowed(raw.reshape(-1, 2), mask, image.shape)[:want]
        return kept

    def _redetect(self, image: Image, tracks: Tracks) -> Tracks:
        p = self.policy
        room = p.max_features - len(tracks)
        if room <= 0:
            self._detected = len(tracks)
            return tracks
        if p.budgets:
            pts = self._detect_budgets(image, tracks.points, room, p.budgets)
        else:
            mask = None
            if len(tracks) and p.min_distance_px > 0:
                mask = self.distance_mask(image.shape, tracks.points)
            pts = self._detect(image, mask, room)
        ids = np.arange(self._next_id, self._next_id + len(pts), dtype=np.int64)
        self._next_id += len(pts)
        merged = Tracks(
            np.concatenate([tracks.ids, ids]),
            np.concatenate([tracks.points, pts]),
            np.concatenate([tracks.ages, np.zeros(len(pts), np.int64)]),
        )
        self._detected = len(merged)
        return merged

    def _detect_budgets(
        self, image: Image, live: FloatArray, room: int, budgets: list[Budget]
    ) -> FloatArray:
        """Top each band up to its count, one detector call per band; features found
        in one band are kept off by the next (bands may overlap)."""
        h, w = image.shape[:2]
        mask = self.distance_mask(image.shape, live)
        found: list[FloatArray] = []
        points = live
        for budget in budgets:
            bounds = band_bounds(budget, w, h)
            want = min(budget.n - int(in_band(points, bounds).sum()), room)
            x0, x1, y0, y1 = bounds
            if want <= 0 or x1 <= x0 or y1 <= y0:
                continue
            band = np.zeros_like(mask)
            band[y0:y1, x0:x1] = mask[y0:y1, x0:x1]
            new = self._detect(image, band, want)
            if len(new):
                found.append(new)
                points = np.concatenate([points, new])
                room -= len(new)
                self._blank(mask, new)
        return np.concatenate(found) if found else np.zeros((0, 2))


def _no_tracks() -> Tracks:
    return Tracks(np.zeros(0, np.int64), np.zeros((0, 2)), np.zeros(0, np.int64))
