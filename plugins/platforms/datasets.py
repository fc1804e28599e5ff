"""TUM RGB-D and EuRoC/ASL folders for the replay platform.

Each layout is read into one :class:`Recording` before the first frame (the
readers are :mod:`tauframe.io.datafiles`, beside the KITTI ones, with the same
one-line errors); the replay's frame loop then treats it like a KITTI folder:

- TUM RGB-D (``rgb.txt``, ``depth.txt``, ``groundtruth.txt``): the colour images
  in ``rgb.txt`` order and times; the motion-capture pose interpolated at each
  image's time (slerp) and re-expressed relative to the first frame, so poses,
  forward speed and angular velocity follow exactly as from KITTI's ``poses.txt``;
  each image's depth map is the one ``depth.txt`` lists nearest in time (within
  ``MAX_DEPTH_GAP_S``, as the benchmark's ``associate.py``), metres = value / 5000.
  TUM folders carry no calibration: the intrinsics and distortion of the Freiburg
  sensor that ``rgb.txt``'s header (or the folder's name) names, as the benchmark
  publishes them, unless the config gives ``camera``.
- EuRoC/ASL (``mav0/cam0/data.csv`` + ``sensor.yaml``, ``mav0/imu0/data.csv``):
  the camera's images and times (ns), its intrinsics and distortion, and the gyro
  rates rotated into the camera frame with both sensors' ``T_BS``; the angular
  velocity of a frame is the gyro's mean over the interval the flow spans.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, replace
from pathlib import Path

import cv2
import numpy as np

from tauframe.config.settings import Intrinsics
from tauframe.core.types import CameraModel, FloatArray, Image, Truth
from tauframe.errors import DataError
from tauframe.io.datafiles import (
    interpolate_poses,
    mean_rate,
    read_file_list,
    read_imu,
    read_sensor_yaml,
    read_trajectory,
)

#: a depth map further than this from its colour image is no truth for it (s)
MAX_DEPTH_GAP_S = 0.02
#: TUM's depth PNGs: 16 bit, metres = value / 5000, 0 = no reading
TUM_DEPTH_SCALE = 1.0 / 5000.0
#: the benchmark's calibration of its three Kinects (fx, fy, cx, cy; d0..d4)
FREIBURG: dict[str, tuple[tuple[float, float, float, float], tuple[float, ...]]] = {
    "1": ((517.3, 516.5, 318.6, 255.3), (0.2624, -0.9531, -0.0054, 0.0026, 1.1633)),
    "2": ((520.9, 521.0, 325.1, 249.7), (0.2312, -0.7849, -0.0033, -0.0001, 0.9172)),
    "3": ((535.4, 539.2, 320.1, 247.6), (0.0, 0.0, 0.0, 0.0, 0.0)),
}
SENSOR = re.compile(r"(?:freiburg|fr)([123])(?![0-9])", re.IGNORECASE)


@dataclass(frozen=True)
class Gyro:
    """Angular-rate samples already in the camera frame (x right, y down, z forward)."""

    times: FloatArray
    rates: FloatArray

    def mean(self, ta: float, tb: float) -> FloatArray | None:
        return mean_rate(self.times, self.rates, ta, tb)


@dataclass(frozen=True)
class Recording:
    """What a dataset folder holds, indexed by frame."""

    files: list[Path]
    times: FloatArray
    poses: FloatArray | None = None  # (n, 3, 4) camera->world, NaN rows where unknown
    depth: tuple[Path | None, ...] | None = None  # per frame, TUM
    depth_scale: float = TUM_DEPTH_SCALE
    intrinsics: Intrinsics | None = None
    distortion: tuple[float, ...] | None = None
    gyro: Gyro | None = None
    calibration: str = ""  # where the intrinsics came from, for error messages


def detect(path: Path) -> str | None:
    """``tum`` or ``euroc`` if ``path`` is laid out as one, else None."""
    if (path / "rgb.txt").is_file():
        return "tum"
    if euroc_root(path) is not None:
        return "euroc"
    return None


def euroc_root(path: Path) -> Path | None:
    """The folder holding ``cam0/`` (``path`` itself or its ``mav0/``)."""
    for root in (path / "mav0", path):
        if (root / "cam0" / "data.csv").is_file():
            return root
    return None


def open_tum(path: Path, increasing: bool) -> Recording:
    rgb = path / "rgb.txt"
    times, names = read_file_list(rgb, increasing)
    files = [path / n for n in names]
    poses = None
    gt = path / "groundtruth.txt"
    if gt.is_file():
        gt_times, gt_poses = read_trajectory(gt)
        poses = relative(interpolate_poses(gt_times, gt_poses, times))
    depth = None
    if (path / "depth.txt").is_file():
        d_times, d_names = read_file_list(path / "depth.txt", increasing=False)
        j = np.clip(np.searchsorted(d_times, times), 1, max(len(d_times) - 1, 1))
        before = np.clip(j - 1, 0, len(d_times) - 1)
        after = np.clip(j, 0, len(d_times) - 1)
        near = np.where(
            np.abs(d_times[before] - times) <= np.abs(d_times[after] - times), before, after
        )
        depth = tuple(
            path / d_names[k] if abs(d_times[k] - t) <= MAX_DEPTH_GAP_S else None
            for k, t in zip(near, times, strict=True)
        )
    intrinsics, distortion, sensor = freiburg(rgb, path)
    where = f"{rgb}: the TUM Freiburg {sensor} calibration"
    return Recording(
        files, times, poses, depth, TUM_DEPTH_SCALE, intrinsics, distortion, calibration=where
    )


def relative(poses: FloatArray) -> FloatArray:
    """Poses relative to the first known one, so the world is the first camera (as in
    KITTI's poses.txt); NaN rows stay NaN."""
    known = np.nonzero(np.isfinite(poses).all(axis=(1, 2)))[0]
    if not len(known):
        return poses
    R0, c0 = poses[known[0]][:, :3], poses[known[0]][:, 3]
    out = np.full_like(poses, np.nan)
    out[known, :, :3] = np.einsum("ji,njk->nik", R0, poses[known, :, :3])
    out[known, :, 3] = (poses[known, :, 3] - c0) @ R0
    return out


def freiburg(rgb: Path, path: Path) -> tuple[Intrinsics | None, tuple[float, ...] | None, str]:
    """The calibration of the Freiburg Kinect that rgb.txt's header or the folder
    names, with the sensor's number."""
    try:
        header = "".join(line for line in rgb.read_text().splitlines()[:3] if line.startswith("#"))
    except (OSError, UnicodeDecodeError):
        header = ""
    found = SENSOR.search(header) or SENSOR.search(path.resolve().name)
    if found is None:
        return None, None, ""
    (fx, fy, cx, cy), dist = FREIBURG[found.group(1)]
    return Intrinsics(fx=fx, fy=fy, cx=cx, cy=cy), dist if any(dist) else None, found.group(1)


def open_euroc(path: Path, increasing: bool) -> Recording:
    root = euroc_root(path)
    if root is None:
        raise DataError(f"platform.path: {path}: no mav0/cam0/data.csv (EuRoC/ASL layout)")
    cam = root / "cam0"
    times, names = read_file_list(cam / "data.csv", increasing, sep=",", scale=1e-9)
    files = [cam / "data" / n for n in names]
    intrinsics = distortion = None
    R_bc = np.eye(3)
    if (cam / "sensor.yaml").is_file():
        s = read_sensor_yaml(cam / "sensor.yaml")
        if "intrinsics" in s:
            fx, fy, cx, cy = s["intrinsics"]
            intrinsics = Intrinsics(fx=fx, fy=fy, cx=cx, cy=cy)
        if s.get("distortion_coefficients"):
            distortion = tuple(s["distortion_coefficients"])
        R_bc = s["T_BS"][:3, :3] if "T_BS" in s else R_bc
    gyro = None
    imu = root / "imu0"
    if (imu / "data.csv").is_file():
        t, w = read_imu(imu / "data.csv")
        R_bi = np.eye(3)
        if (imu / "sensor.yaml").is_file():
            s = read_sensor_yaml(imu / "sensor.yaml")
            R_bi = s["T_BS"][:3, :3] if "T_BS" in s else R_bi
        # omega_cam = R_cb R_bi omega_imu: the same rigid body, seen in the camera's axes
        gyro = Gyro(t, w @ (R_bc.T @ R_bi).T)
    where = f"{cam / 'sensor.yaml'}: intrinsics"
    return Recording(
        files, times, intrinsics=intrinsics, distortion=distortion, gyro=gyro, calibration=where
    )


class Undistorter:
    """Remaps images (and depth maps, nearest-neighbour) to the pinhole camera with
    the same intrinsics, so the flow, derotation and the ROIs see straight lines."""

    def __init__(self, K: Intrinsics, distortion: tuple[float, ...], width: int, height: int):
        M = np.array([[K.fx, 0.0, K.cx], [0.0, K.fy, K.cy], [0.0, 0.0, 1.0]])
        D = np.array(distortion, dtype=np.float64)
        self.size = (width, height)
        self.maps = cv2.initUndistortRectifyMap(M, D, None, M, self.size, cv2.CV_32FC1)

    def __call__(self, image: np.ndarray, nearest: bool = False) -> np.ndarray:
        if (image.shape[1], image.shape[0]) != self.size:
            return image  # the replay reports the size change
        mode = cv2.INTER_NEAREST if nearest else cv2.INTER_LINEAR
        out: np.ndarray = cv2.remap(image, self.maps[0], self.maps[1], mode)
        return out


def read_depth_map(file: Path, scale: float) -> FloatArray | None:
    """A 16-bit depth PNG in metres (NaN where there is no reading), or None if unreadable."""
    raw = cv2.imread(str(file), cv2.IMREAD_UNCHANGED)
    if raw is None or raw.ndim != 2 or raw.dtype != np.uint16:
        return None
    depth: FloatArray = np.where(raw > 0, raw.astype(np.float64) * scale, np.nan)
    return depth


class DatasetReplay:
    """What the replay's frame loop adds for a TUM or EuRoC folder: undistortion of
    each image, its depth map (TUM) and the gyro's mean rate (EuRoC)."""

    def __init__(
        self,
        rec: Recording,
        distortion: list[float] | None,
        undistort: bool,
        intrinsics: Intrinsics | None,
        path: Path,
    ) -> None:
        self.rec = rec
        dist = tuple(distortion) if distortion is not None else rec.distortion
        self.distortion = dist if undistort and dist and any(dist) else None
        if self.distortion is not None and intrinsics is None:
            raise DataError(f"platform.distortion: {path}: undistorting needs platform.camera")
        self.intrinsics = intrinsics
        self.undistorter: Undistorter | None = None

    def image(self, image: Image) -> Image:
        """The image remapped to the pinhole camera when the lens' distortion is known."""
        if self.distortion is None or self.intrinsics is None:
            return image
        if self.undistorter is None:
            h, w = image.shape[:2]
            self.undistorter = Undistorter(self.intrinsics, self.distortion, w, h)
        out: Image = self.undistorter(image)
        return out

    def extras(
        self,
        span: tuple[float, float],
        i: int,
        omega: FloatArray | None,
        truth: Truth | None,
        camera: CameraModel,
        use_gyro: bool,
    ) -> tuple[FloatArray | None, Truth | None] | str:
        """Frame i's angular velocity over ``span`` (the gyro's, where there is one)
        and its truth with the depth map; a problem line if the depth map is bad."""
        rec = self.rec
        if rec.gyro is not None and use_gyro:
            omega = rec.gyro.mean(*span)
        file = rec.depth[i] if rec.depth is not None else None
        if file is None:
            return omega, truth
        depth = read_depth_map(file, rec.depth_scale)
        if depth is None:
            return f"{file}: frame {i}: cannot read this depth map (16-bit PNG expected)"
        if depth.shape != (camera.height, camera.width):
            h, w = depth.shape
            return f"{file}: frame {i}: depth map size {w}x{h} differs from the image's"
        if self.undistorter is not None:
            depth = self.undistorter(depth, nearest=True)
        return omega, replace(truth or Truth(), depth=depth)
