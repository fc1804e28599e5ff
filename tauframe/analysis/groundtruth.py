"""Ground truth for tau on a recorded KITTI-style sequence (used by ``eval-tau``).

The true time-to-transit of a feature at frame k is tau = Z / v_forward: Z its
depth along frame k's optical axis, v_forward the camera's speed along that axis.
Where they come from, in order:

- ``poses.txt`` (KITTI, camera->world): v_forward and the angular velocity from
  consecutive poses; Z by linear multi-view triangulation of the feature's last
  ``views`` tracked positions with those poses. With only the previous and the
  current position (views = 2) Z is computed from the very displacement the
  estimate uses, so tracking error largely cancels in the ratio (a falsely narrow
  spread); more views make the truth independent of the last step.
- a frame-0 depth (``disparity.png``, Z = fx b / d, or ``depth.npy`` in metres) and
  no poses: each frame's pose relative to frame 0 by PnP (cv2.solvePnPRansac, then
  Levenberg-Marquardt on the inliers) of the tracked frame-0 features' 3-D points,
  so Z_k = (R_k X + t_k)_z, and v_forward and omega follow as with poses.
  ``speed`` instead assumes straight motion at that many metres per frame.

A feature has no truth when its 3-D point does not reproject within
``max_reproj`` px onto its tracked positions (a drifted track, a moving object) or
lies behind the camera (with ``speed``, only the latter is checked).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from tauframe.core.geometry import (
    backproject,
    project,
    rotation_matrix,
    to_camera,
    triangulate,
)
from tauframe.core.types import CameraModel, FloatArray, checked_camera
from tauframe.errors import DataError, UserError
from tauframe.io.datafiles import (
    IMAGE_SUFFIXES,
    natural_key,
    read_calib,
    read_image,
    read_numbers,
    read_times,
    unreadable,
)

DEPTH_FILES = ("disparity.png", "depth.npy")


@dataclass(frozen=True)
class RecordedSequence:
    """A recorded sequence and what is known about it."""

    path: Path
    files: list[Path]
    camera: CameraModel
    times: FloatArray
    poses: FloatArray | None  # (n, 3, 4) camera->world
    depth0: FloatArray | None  # depth of frame 0 in metres, NaN where unknown


def frame_files(folder: Path) -> list[Path]:
    """Images in natural order, depth maps left out; a ``left.*`` image (the slambook
    layout: left.png, then 000001.png ...) is frame 0, the one the disparity is of."""
    depth_maps = ("disparity", "depth")
    files = [
        p
        for p in folder.iterdir()
        if p.suffix.lower() in IMAGE_SUFFIXES and not p.stem.startswith(depth_maps)
    ]
    files.sort(key=natural_key)
    return sorted(files, key=lambda p: p.stem != "left")


def parse_camera(text: str) -> tuple[float, float, float, float]:
    try:
        fx, fy, cx, cy = (float(v) for v in text.split(","))
    except ValueError:
        raise UserError(f"--camera: expected FX,FY,CX,CY in pixels, got {text!r}") from None
    if fx <= 0 or fy <= 0:
        raise UserError(f"--camera: focal lengths must be > 0, got {text!r}")
    return fx, fy, cx, cy


def load_sequence(
    path: Path, camera: str | None = None, baseline: float | None = None, fps: float = 10.0
) -> RecordedSequence:
    if not path.is_dir():
        raise DataError(f"{path}: no such folder")
    folder = path / "image_0" if (path / "image_0").is_dir() else path
    files = frame_files(folder)
    if len(files) < 2:
        raise DataError(f"{folder}: {len(files)} image(s); eval-tau needs at least 2 frames")
    first, said = read_image(files[0])  # libpng's words in tauframe's one line
    if first is None:
        raise DataError(unreadable(files[0], 0, said))
    h, w = first.shape[:2]
    calib = path / "calib.txt"
    P = read_numbers(calib, None) if calib.is_file() else None
    if camera is not None:
        cam = CameraModel(*parse_camera(camera), w, h)
    elif P is not None:  # read as the replay reads it: a bad P0 names calib.txt and its line
        cam = checked_camera(*read_calib(calib), w, h, f"{calib}: P0")
    else:
        raise DataError(f"{path}: no calib.txt; give the intrinsics with --camera FX,FY,CX,CY")
    times_file = path / "times.txt"
    times = read_times(times_file) if times_file.is_file() else np.arange(len(files)) / fps
    poses = None
    if (path / "poses.txt").is_file():
        poses = read_numbers(path / "poses.txt", 12).reshape(-1, 3, 4)
    for name, n in (
        ("times.txt", len(times)),
        ("poses.txt", len(poses) if poses is not None else 0),
    ):
        if (path / name).is_file() and n != len(files):
            raise DataError(
                f"{path / name}: {n} entries for {len(files)} images; counts must match"
            )
    if baseline is None and P is not None and len(P) > 1 and P[1, 0] > 0:
        baseline = -P[1, 3] / P[1, 0]  # KITTI: P1 = K [I | -b e_x]
    depth0 = read_depth(path, cam, baseline)
    if poses is None and depth0 is None:
        raise DataError(
            f"{path}: no poses.txt and no {' or '.join(DEPTH_FILES)}: nothing to compute"
            " the true tau from"
        )
    return RecordedSequence(path, files, cam, times, poses, depth0)


def read_depth(path: Path, cam: CameraModel, baseline: float | None) -> FloatArray | None:
    """Frame 0's depth: disparity in pixels (uint16: KITTI's 1/256 px; 0 = unknown)
    turned into Z = fx b / d, or a float array of metres."""
    depth: FloatArray
    if (path / "depth.npy").is_file():
        depth = np.asarray(np.load(path / "depth.npy"), dtype=np.float64)
        src = path / "depth.npy"
    elif (path / "disparity.png").is_file():
        src = path / "disparity.png"
        if baseline is None or baseline <= 0:
            raise DataError(f"{src}: disparity needs the stereo baseline; give --baseline METRES")
        raw = cv2.imread(str(src), cv2.IMREAD_UNCHANGED)
        if raw is None or raw.ndim != 2:
            raise DataError(f"{src}: cannot read a single-channel disparity image")
        d = raw.astype(np.float64) / (256.0 if raw.dtype == np.uint16 else 1.0)
        with np.errstate(divide="ignore"):
            depth = np.where(d > 0, cam.fx * baseline / d, np.nan)
    else:
        return None
    if depth.shape != (cam.height, cam.width):
        raise DataError(
            f"{src}: size {depth.shape[::-1]} differs from the images' {cam.width}x{cam.height}"
        )
    return depth


class GroundTruth:
    """Camera poses per frame and each feature's 3-D point, whichever way they are known."""

    def __init__(self, seq: RecordedSequence, speed: float | None, views: int, max_reproj: float):
        self.seq = seq
        self.speed = speed
        self.views = views
        self.max_reproj = max_reproj
        # assumed straight motion reprojects a real, slightly turning camera's tracks
        # several pixels off, so it can only check that points are in front
        self.check_px = math.inf if speed is not None and seq.poses is None else max_reproj
        self.poses: list[FloatArray] = []
        self.world: dict[int, FloatArray] = {}  # id -> world point from the depth map
        self.history: dict[int, list[tuple[int, FloatArray]]] = {}
        self.source = "poses" if seq.poses is not None else "pnp" if speed is None else "speed"

    def start(self, ids: Any, points: FloatArray) -> None:
        """Frame 0: its pose, and the 3-D points of the features detected in it."""
        pose = (
            self.seq.poses[0]
            if self.seq.poses is not None
            else np.hstack([np.eye(3), np.zeros((3, 1))])
        )
        self.poses.append(pose)
        depth = self.seq.depth0
        if depth is None or not len(points):
            return
        h, w = depth.shape
        xi = np.clip(np.rint(points[:, 0]).astype(int), 0, w - 1)
        yi = np.clip(np.rint(points[:, 1]).astype(int), 0, h - 1)
        z = depth[yi, xi]
        ok = np.isfinite(z) & (z > 0)
        Xw = backproject(points[ok], z[ok], self.seq.camera) @ pose[:, :3].T + pose[:, 3]
        self.world.update(zip((int(i) for i in ids[ok]), Xw, strict=True))

    def step(self, k: int, ids: Any, points0: FloatArray, points: FloatArray) -> FloatArray:
        """Frame k >= 1: record the tracks and return this frame's pose."""
        history: dict[int, list[tuple[int, FloatArray]]] = {}
        for i, p0, p1 in zip(ids.tolist(), points0, points, strict=True):
            h = self.history.get(i) or [(k - 1, p0)]
            history[i] = [*h, (k, p1)][-self.views :]
        self.history = history
        pose: FloatArray
        if self.seq.poses is not None:
            pose = self.seq.poses[k]
        elif self.speed is not None:
            pose = np.hstack([np.eye(3), np.array([[0.0], [0.0], [k * self.speed]])])
        else:
            pose = self._pnp(k, ids, points)
        self.poses.append(pose)
        return pose

    def _pnp(self, k: int, ids: Any, points: FloatArray) -> FloatArray:
        have = np.array([int(i) in self.world for i in ids], dtype=bool)
        obj = np.array([self.world[int(i)] for i in ids[have]]).reshape(-1, 3)
        img = points[have]
        c = self.seq.camera
        K = np.array([[c.fx, 0.0, c.cx], [0.0, c.fy, c.cy], [0.0, 0.0, 1.0]])
        prev = self.poses[-1]
        R0 = prev[:, :3].T
        rvec0, _ = cv2.Rodrigues(R0)
        tvec0 = -R0 @ prev[:, 3]
        found = None
        if len(obj) >= 6:
            found = cv2.solvePnPRansac(
                obj,
                img,
                K,
                None,
                rvec0.copy(),
                tvec0.reshape(3, 1).copy(),
                useExtrinsicGuess=True,
                iterationsCount=300,
                reprojectionError=self.max_reproj,
                confidence=0.999,
            )
        if found is None or found[3] is None or len(found[3]) < 6:
            raise DataError(
                f"{self.seq.files[k]}: frame {k}: PnP found no pose from {len(obj)} tracked"
                " features with depth (need 6 consistent ones); give --speed M_PER_FRAME"
            )
        _, rvec, tvec, inliers = found
        sel = inliers.reshape(-1)
        rvec, tvec = cv2.solvePnPRefineLM(obj[sel], img[sel], K, None, rvec, tvec)
        R = rotation_matrix(rvec.reshape(3))
        pose: FloatArray = np.hstack([R.T, (-R.T @ tvec.reshape(3))[:, None]])
        return pose

    def depth(self, k: int, ids: Any, points0: FloatArray, points: FloatArray) -> FloatArray:
        """Z along frame k's optical axis of each feature; NaN where it has no truth."""
        n = len(ids)
        Z = np.full(n, np.nan)
        if n == 0:
            return Z
        seeded = np.array([int(i) in self.world for i in ids], dtype=bool)
        groups: dict[int, list[int]] = {}
        for j in np.nonzero(~seeded)[0]:
            groups.setdefault(len(self.history.get(int(ids[j]), [])), []).append(int(j))
        if seeded.any():
            X = np.array([self.world[int(i)] for i in ids[seeded]])
            pts = np.stack([points0[seeded], points[seeded]], axis=1)
            frames = np.tile([k - 1, k], (int(seeded.sum()), 1))
            Z[seeded] = self._checked(k, X, pts, frames)
        for m, rows in groups.items():
            if m < 2:
                continue
            obs = [self.history[int(ids[j])] for j in rows]
            pts = np.array([[p for _, p in o] for o in obs])
            frames = np.array([[f for f, _ in o] for o in obs])
            poses = np.stack([self.poses[f] for f in frames.reshape(-1)]).reshape(
                len(rows), m, 3, 4
            )
            X = triangulate(pts, poses, self.seq.camera)
            Z[rows] = self._checked(k, X, pts, frames)
        return Z

    def _checked(self, k: int, X: FloatArray, pts: FloatArray, frames: Any) -> FloatArray:
        """Depth in frame k of points that reproject onto every view used, else NaN."""
        ok = np.isfinite(X).all(axis=1)
        for v in range(pts.shape[1]):
            poses = np.stack([self.poses[f] for f in frames[:, v]])
            Xc = np.einsum("nij,ni->nj", poses[:, :, :3], X - poses[:, :, 3])
            err = np.linalg.norm(project(Xc, self.seq.camera) - pts[:, v], axis=1)
            with np.errstate(invalid="ignore"):
                ok &= (Xc[:, 2] > 0) & (err <= self.check_px)
        Z: FloatArray = np.where(ok, to_camera(np.nan_to_num(X), self.poses[k])[:, 2], np.nan)
        return Z
