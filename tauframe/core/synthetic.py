"""A synthetic camera over a textured plane, with exact ground truth.

The scene is a fronto-parallel textured plane at distance ``z0`` ahead of a camera
that moves forward at ``v``, sideways at ``v_lateral`` and turns at ``yaw_rate``.
Each image is the exact pinhole projection of the plane (one homography per frame),
so every pixel's depth, and therefore its true time-to-transit Z / v_forward, is
known. It needs no assets and no renderer: the demo, the benchmark and the
perception tests all use it.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import cv2
import numpy as np

from tauframe.core.geometry import rotation_matrix
from tauframe.core.types import CameraModel, FloatArray, Frame, Image, Truth


def make_texture(width: int, height: int, seed: int, density: float = 1.0) -> Image:
    """A seeded texture with blobs and shapes: plenty of corners at several scales."""
    rng = np.random.default_rng(seed)
    base = rng.random((max(height // 8, 2), max(width // 8, 2)))
    tex = cv2.resize(base, (width, height), interpolation=cv2.INTER_CUBIC)
    img = (np.clip(tex, 0, 1) * 120 + 60).astype(np.uint8)
    n = int(density * width * height / 900)
    for _ in range(n):
        x, y = int(rng.integers(0, width)), int(rng.integers(0, height))
        size = int(rng.integers(3, 14))
        shade = int(rng.integers(0, 256))
        kind = rng.integers(0, 3)
        if kind == 0:
            cv2.circle(img, (x, y), size, shade, -1)
        elif kind == 1:
            cv2.rectangle(img, (x - size, y - size), (x + size, y + size), shade, -1)
        else:
            pts = np.array([[x, y - size], [x - size, y + size], [x + size, y + size]])
            cv2.fillConvexPoly(img, pts.astype(np.int32), shade)
    out: Image = cv2.GaussianBlur(img, (3, 3), 0.8)
    return out


@dataclass(frozen=True)
class PlaneScene:
    width: int = 640
    height: int = 480
    hfov_rad: float = math.radians(70.0)
    fps: float = 30.0
    z0: float = 12.0
    v: float = 1.0
    v_lateral: float = 0.0
    yaw_rate: float = 0.0  # rad/s, positive turns left
    seed: int = 0
    noise_std: float = 0.0

    @property
    def camera(self) -> CameraModel:
        return CameraModel.from_hfov(self.width, self.height, self.hfov_rad)

    def pose(self, t: float) -> tuple[FloatArray, FloatArray]:
        """Camera rotation (world<-camera) and position at time t. The world frame is
        the camera frame at t = 0 (x right, y down, z forward)."""
        theta = self.yaw_rate * t
        R = rotation_matrix(np.array([0.0, -theta, 0.0]))
        if abs(self.yaw_rate) < 1e-12:
            C = np.array([self.v_lateral * t, 0.0, self.v * t])
        else:
            # body velocity (v_lateral, 0, v) rotated by the heading, integrated exactly
            w = self.yaw_rate
            s, c = math.sin(theta), math.cos(theta)
            fwd = np.array([-(1 - c) / w, 0.0, s / w])  # integral of R e_z dt
            lat = np.array([s / w, 0.0, (1 - c) / w])  # integral of R e_x dt
            C = self.v * fwd + self.v_lateral * lat
        return R, C

    def omega(self) -> FloatArray:
        return np.array([0.0, -self.yaw_rate, 0.0])

    def frames(self, n: int, t0: float = 0.0) -> Iterator[Frame]:
        cam = self.camera
        K = np.array([[cam.fx, 0, cam.cx], [0, cam.fy, cam.cy], [0, 0, 1.0]])
        margin = 3.0
        tw, th = int(self.width * margin), int(self.height * margin)
        texture = make_texture(tw, th, self.seed)
        m = self.z0 / cam.fx  # metres per texel: scale 1 at the start
        A = np.array([[m, 0, -m * tw / 2], [0, m, -m * th / 2], [0, 0, self.z0]])
        rng = np.random.default_rng(self.seed + 1)
        us, vs = np.meshgrid(np.arange(self.width) + 0.0, np.arange(self.height) + 0.0)
        rays = np.stack([(us - cam.cx) / cam.fx, (vs - cam.cy) / cam.fy, np.ones_like(us)])
        for i in range(n):
            t = t0 + i / self.fps
            R, C = self.pose(t)
            H = K @ R.T @ (A - np.outer(C, [0, 0, 1.0]))
            img = cv2.warpPerspective(texture, H, (self.width, self.height), flags=cv2.INTER_LINEAR)
            if self.noise_std > 0:
                noisy = img + rng.normal(0, self.noise_std, img.shape)
                img = np.clip(noisy, 0, 255).astype(np.uint8)
            world_z = np.tensordot(R[2], rays, axes=1)
            depth = (self.z0 - C[2]) / world_z
            v_fwd = float((R.T @ self._velocity(t))[2])
            yaw = self.yaw_rate * t
            truth = Truth(
                x=float(C[2]),
                y=float(-C[0]),
                yaw=yaw,
                v_forward=v_fwd,
                depth=depth,
                T_world_cam=np.vstack([np.hstack([R, C[:, None]]), [0, 0, 0, 1.0]]),
            )
            yield Frame(i, t, img, cam, omega=self.omega(), truth=truth)

    def _velocity(self, t: float) -> FloatArray:
        R, _ = self.pose(t)
        v: FloatArray = R @ np.array([self.v_lateral, 0.0, self.v])
        return v
