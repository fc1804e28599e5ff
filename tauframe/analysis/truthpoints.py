"""Truth for tau that does not come from the evaluated tracks (``eval-tau`` on a
sequence with poses, e.g. kitti_turn_seq).

The old truth triangulates the very tracks it scores, so a tracking error or a
moving object biases truth and estimate alike (its IQR was 0.05 where an
independent truth gives 0.25-0.35). Here the evaluator finds its *own* corners
(Shi-Tomasi, not the pipeline's detector), tracks them with its own strict
forward-backward-checked Lucas-Kanade, and triangulates each over its last
``views`` positions with the ground-truth poses, keeping a point only if it
reprojects within ``max_reproj`` px onto every view and is well conditioned: its
parallax (the angle at which its rays from the first and last view meet, in
pixels: f times the angle) is at least ``min_parallax_ratio`` times its own rms
reprojection residual (floored at ``noise_px``). A scored feature's true depth is
the median depth of the evaluator's points within ``radius`` px of it (none: no
truth).

Why relative to the point's own residual and not a fixed angle: near the focus of
expansion the rays of forward motion hardly diverge, and the reprojection check
cannot see a depth error along the ray, so an ill-conditioned point must be
refused; but the parallax of a static point is baseline x sin(angle from the FOE)
/ depth, so a fixed angle keeps the *near* points of a region and drops its far
ones. On kitti_turn_seq a 0.5 deg threshold kept 113 of the 1126 corners of the
centre ROI that reproject (their median parallax is 0.23 deg): the vehicles ahead
at its lower edge, a population the ROI's value (dominated by the far scene) is
not made of. A parallax of three times the residual bounds the depth error at about
a third (typically a few percent: 2.9 px of parallax against a 0.25 px residual)
and keeps 88 % of the ROI's corners there, near and far alike
(docs/perception.md, "The centre ROI").
"""

from __future__ import annotations

import cv2
import numpy as np

from tauframe.core.geometry import project, to_camera, triangulate
from tauframe.core.types import CameraModel, FloatArray, Image, Roi


class CornerTruth:
    """The evaluator's corners of the current frame with their triangulated depth."""

    def __init__(
        self,
        camera: CameraModel,
        views: int = 5,
        max_reproj: float = 1.0,
        max_corners: int = 1500,
        radius: float = 6.0,
        min_parallax_deg: float = 0.0,
        min_parallax_ratio: float = 3.0,
        noise_px: float = 0.1,
    ) -> None:
        self.camera = camera
        self.views = max(views, 3)
        self.max_reproj = max_reproj
        self.max_corners = max_corners
        self.radius = radius
        self.min_parallax = np.radians(min_parallax_deg)  # an absolute floor (default none)
        self.min_parallax_ratio = min_parallax_ratio
        self.noise_px = noise_px  # LK's accuracy: a residual below it is luck
        self.image: Image | None = None
        self.tracks: list[list[tuple[int, FloatArray]]] = []
        self.points = np.zeros((0, 2))  # pixels in the current frame with a depth
        self.depths = np.zeros(0)

    def step(self, k: int, image: Image, poses: list[FloatArray]) -> None:
        """Frame k (poses[0..k] known): track, top up, triangulate."""
        if self.image is not None and self.tracks:
            p0 = np.array([t[-1][1] for t in self.tracks], dtype=np.float32)
            lk = {"winSize": (15, 15), "maxLevel": 3}
            p1, st, _ = cv2.calcOpticalFlowPyrLK(self.image, image, p0, None, **lk)
            back, st2, _ = cv2.calcOpticalFlowPyrLK(image, self.image, p1, None, **lk)
            ok = (st.ravel() == 1) & (st2.ravel() == 1)
            ok &= np.linalg.norm(back.reshape(-1, 2) - p0.reshape(-1, 2), axis=1) < 0.3
            h, w = image.shape[:2]
            q = p1.reshape(-1, 2).astype(np.float64)
            ok &= (q[:, 0] >= 0) & (q[:, 0] < w) & (q[:, 1] >= 0) & (q[:, 1] < h)
            self.tracks = [
                [*t, (k, q[j])][-self.views :] for j, t in enumerate(self.tracks) if ok[j]
            ]
        self._top_up(k, image)
        self.image = image
        self._triangulate(k, poses)

    def _top_up(self, k: int, image: Image) -> None:
        missing = self.max_corners - len(self.tracks)
        if missing < self.max_corners // 4:
            return
        mask = np.full(image.shape[:2], 255, np.uint8)
        for t in self.tracks:
            cv2.circle(mask, (int(t[-1][1][0]), int(t[-1][1][1])), 7, 0, -1)
        found = cv2.goodFeaturesToTrack(image, missing, 0.01, 7, mask=mask)
        if found is not None:
            self.tracks += [[(k, p.astype(np.float64))] for p in found.reshape(-1, 2)]

    def _triangulate(self, k: int, poses: list[FloatArray]) -> None:
        full = [t for t in self.tracks if len(t) >= self.views]
        if not full:
            self.points, self.depths = np.zeros((0, 2)), np.zeros(0)
            return
        pts = np.array([[p for _, p in t] for t in full])
        frames = np.array([[f for f, _ in t] for t in full])
        P = np.stack([poses[f] for f in frames.reshape(-1)]).reshape(len(full), self.views, 3, 4)
        X = triangulate(pts, P, self.camera)
        ok = np.isfinite(X).all(axis=1)
        sq = np.zeros(len(full))
        for v in range(self.views):
            Xc = np.einsum("nij,ni->nj", P[:, v, :, :3], np.nan_to_num(X) - P[:, v, :, 3])
            err = np.linalg.norm(project(Xc, self.camera) - pts[:, v], axis=1)
            sq += np.nan_to_num(err, nan=np.inf) ** 2
            with np.errstate(invalid="ignore"):
                ok &= (Xc[:, 2] > 0) & (err <= self.max_reproj)
        # near the focus of expansion the rays of forward motion hardly diverge: the
        # reprojection check cannot see a depth error along the ray, the parallax
        # against the point's own residual can (the module's docstring: why not a
        # fixed angle)
        a = np.nan_to_num(X) - P[:, 0, :, 3]
        b = np.nan_to_num(X) - P[:, -1, :, 3]
        with np.errstate(invalid="ignore", divide="ignore"):
            cos = np.einsum("ij,ij->i", a, b) / (
                np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1)
            )
        angle = np.arccos(np.clip(cos, -1.0, 1.0))
        rms = np.maximum(np.sqrt(sq / self.views), self.noise_px)
        f = (self.camera.fx + self.camera.fy) / 2.0
        ok &= (angle >= self.min_parallax) & (f * angle >= self.min_parallax_ratio * rms)
        self.points = pts[ok, -1]
        self.depths = to_camera(X[ok], poses[k])[:, 2]

    def depth_at(self, points: FloatArray) -> FloatArray:
        """Median depth of the evaluator's points within ``radius`` px; NaN where none."""
        out = np.full(len(points), np.nan)
        if not len(self.points) or not len(points):
            return out
        d2 = ((points[:, None, :] - self.points[None, :, :]) ** 2).sum(axis=2)
        near = d2 <= self.radius**2
        for i in np.nonzero(near.any(axis=1))[0]:
            out[i] = float(np.median(self.depths[near[i]]))
        return out

    def in_roi(self, roi: Roi) -> FloatArray:
        """Depths of the evaluator's points inside ``roi``."""
        depths: FloatArray = (
            self.depths[roi.contains(self.points)] if len(self.points) else self.depths
        )
        return depths
