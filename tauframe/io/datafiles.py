"""The files of a recording: image listing, timestamps, KITTI poses and calibration.

Core, not part of the replay plugin, because the replay platform and ``eval-tau``
(tauframe.analysis.groundtruth) read the same KITTI-style folders with the same rules.

Each reader checks what the replay relies on (finite numbers, the count per line,
increasing times, rotations that are rotations) and reports a problem as one
DataError line naming the file and line, so a bad recording fails before the
first frame rather than as a wrong tau in the middle of a run.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from tauframe.core.types import FloatArray
from tauframe.errors import DataError

IMAGE_SUFFIXES = {".png", ".jpg", ".jpeg", ".bmp", ".pgm", ".ppm", ".tif", ".tiff"}


def natural_key(path: Path) -> list[Any]:
    import re

    return [int(p) if p.isdigit() else p for p in re.split(r"(\d+)", path.name)]


def read_image(path: Path, flags: int | None = None) -> tuple[Any, str]:
    """``cv2.imread`` (greyscale by default) and what its decoder said: libpng and
    libjpeg print to the C stderr ("libpng error: IDAT: CRC error"), which would
    come before, and apart from, the one line tauframe reports. Captured here, the
    words go into that line; the image is None where it cannot be read."""
    import sys
    import tempfile

    import cv2

    mode = cv2.IMREAD_GRAYSCALE if flags is None else flags
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError):  # no real file descriptors (an embedded interpreter)
        return cv2.imread(str(path), mode), ""
    with tempfile.TemporaryFile() as sink:
        try:
            os.dup2(sink.fileno(), 2)
            image = cv2.imread(str(path), mode)
        finally:
            os.dup2(saved, 2)
            os.close(saved)
        sink.seek(0)
        said = " ".join(sink.read(2000).decode("utf-8", "replace").split())
    return image, said


def unreadable(path: Path, frame: int, said: str) -> str:
    """The one line for an image that cannot be read, with the decoder's words."""
    return f"{path}: frame {frame}: cannot read this image" + (f" ({said})" if said else "")


def read_text(path: Path, expected: str = "numbers") -> str:
    """A recording's text file; unreadable or non-UTF-8 bytes are one DataError line
    naming the file and the line of the first bad byte, and what was ``expected``."""
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise DataError(f"{path}: cannot read this file ({exc.strerror or exc})") from None
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        raise DataError(
            f"{path}:{line}: not UTF-8 text (byte 0x{raw[exc.start]:02x} at offset"
            f" {exc.start}); expected {expected}"
        ) from None


def read_numbers(path: Path, per_line: int | None) -> FloatArray:
    rows: list[list[float]] = []
    for lineno, line in enumerate(read_text(path).splitlines(), 1):
        text = line.split(":", 1)[1] if ":" in line else line
        if not text.strip():
            continue
        try:
            values = [float(v) for v in text.split()]
        except ValueError:
            raise DataError(f"{path}:{lineno}: expected numbers, got {line[:40]!r}") from None
        if per_line is not None and len(values) != per_line:
            raise DataError(f"{path}:{lineno}: expected {per_line} numbers, got {len(values)}")
        if rows and per_line is None and len(values) != len(rows[0]):
            raise DataError(
                f"{path}:{lineno}: expected {len(rows[0])} numbers as on the first line,"
                f" got {len(values)}"
            )
        rows.append(values)
    if not rows:
        raise DataError(f"{path}: no numbers in this file")
    return np.array(rows, dtype=np.float64)


def read_times(path: Path, increasing: bool = True) -> FloatArray:
    """Timestamps, one per line; ``increasing=False`` leaves out-of-order times to the
    frame loop (``on_bad_frame: skip`` skips their frames)."""
    times = read_numbers(path, 1).reshape(-1)
    if not np.isfinite(times).all():
        i = int(np.nonzero(~np.isfinite(times))[0][0])
        raise DataError(f"{path}: timestamp {i + 1} is {times[i]}; expected a finite number")
    bad = np.nonzero(np.diff(times) <= 0)[0]
    if len(bad) and increasing:
        i = int(bad[0]) + 1
        raise DataError(
            f"{path}: timestamps must increase; line {i + 1} ({times[i]}) follows {times[i - 1]}"
        )
    return times


def read_poses(path: Path) -> FloatArray:
    """KITTI poses (3x4 camera-to-world per line), each a finite rigid transform."""
    poses = read_numbers(path, 12).reshape(-1, 3, 4)
    for i, pose in enumerate(poses):
        R = pose[:, :3]
        if not np.isfinite(pose).all():
            raise DataError(f"{path}: pose {i + 1}: expected finite numbers, got {pose.ravel()}")
        error = float(np.abs(R.T @ R - np.eye(3)).max())
        if error > 1e-3 or np.linalg.det(R) < 0:
            raise DataError(
                f"{path}: pose {i + 1}: its left 3x3 is not a rotation (|RᵀR - I| = {error:.3g});"
                " expected KITTI camera-to-world poses"
            )
    return poses


# --- TUM RGB-D and EuRoC/ASL recordings ------------------------------------------
# The same rules as the KITTI readers: one DataError line naming the file and line.


def read_rows(path: Path, sep: str | None = None) -> list[tuple[int, list[str]]]:
    """Non-blank, non-comment (``#``) lines of a listing, split into fields."""
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise DataError(f"{path}: cannot read this file ({exc.__class__.__name__})") from None
    rows = []
    for lineno, line in enumerate(text.splitlines(), 1):
        if line.strip() and not line.lstrip().startswith("#"):
            rows.append((lineno, [f.strip() for f in line.split(sep)]))
    if not rows:
        raise DataError(f"{path}: no entries in this file")
    return rows


def _number(path: Path, lineno: int, text: str, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise DataError(f"{path}:{lineno}: expected {what}, got {text[:40]!r}") from None
    if not np.isfinite(value):
        raise DataError(f"{path}:{lineno}: {what} is {value}; expected a finite number")
    return value


def _increasing(path: Path, times: FloatArray, linenos: list[int]) -> None:
    bad = np.nonzero(np.diff(times) <= 0)[0]
    if len(bad):
        i = int(bad[0]) + 1
        raise DataError(
            f"{path}:{linenos[i]}: timestamps must increase; {times[i]} follows {times[i - 1]}"
        )


def read_file_list(
    path: Path, increasing: bool = True, sep: str | None = None, scale: float = 1.0
) -> tuple[FloatArray, list[str]]:
    """``timestamp filename`` per line (TUM ``rgb.txt``/``depth.txt``; EuRoC's
    ``data.csv`` with ``sep=","`` and ``scale=1e-9`` for nanoseconds): times in
    seconds and the file names as written."""
    times, names, linenos = [], [], []
    for lineno, fields in read_rows(path, sep):
        if len(fields) < 2 or not fields[1]:
            raise DataError(f"{path}:{lineno}: expected 'timestamp filename', got {fields!r:.60}")
        times.append(_number(path, lineno, fields[0], "a timestamp") * scale)
        names.append(fields[1])
        linenos.append(lineno)
    t = np.array(times, dtype=np.float64)
    if increasing:
        _increasing(path, t, linenos)
    return t, names


def quaternion_matrix(qx: float, qy: float, qz: float, qw: float) -> FloatArray:
    """Rotation matrix of a unit quaternion (Hamilton, x y z w as TUM writes it)."""
    R: FloatArray = np.array(
        [
            [1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * qw), 2 * (qx * qz + qy * qw)],
            [2 * (qx * qy + qz * qw), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * qw)],
            [2 * (qx * qz - qy * qw), 2 * (qy * qz + qx * qw), 1 - 2 * (qx * qx + qy * qy)],
        ]
    )
    return R


def read_trajectory(
    path: Path, order: str = "txyzq", sep: str | None = None, scale: float = 1.0
) -> tuple[FloatArray, FloatArray]:
    """A pose trajectory: times (s) and (n, 3, 4) poses [R | t].

    ``txyzq``: TUM ``groundtruth.txt``, ``timestamp tx ty tz qx qy qz qw``;
    ``tpqw``: EuRoC ``state_groundtruth_estimate0/data.csv``, ``t[ns], p xyz, q w x y z``
    (more columns follow). A quaternion whose norm is not about 1 is an error (a
    column shifted, a corrupt line), then it is normalised.
    """
    times, poses, linenos = [], [], []
    for lineno, fields in read_rows(path, sep):
        if len(fields) < 8:
            raise DataError(
                f"{path}:{lineno}: expected 8 numbers (t, position, quaternion), got {len(fields)}"
            )
        v = [_number(path, lineno, f, "a number") for f in fields[:8]]
        q = np.array(v[4:8] if order == "txyzq" else [*v[5:8], v[4]])
        norm = float(np.linalg.norm(q))
        if abs(norm - 1.0) > 0.01:
            raise DataError(
                f"{path}:{lineno}: quaternion norm {norm:.4g}; expected a unit quaternion"
            )
        R = quaternion_matrix(*(q / norm))
        times.append(v[0] * scale)
        poses.append(np.hstack([R, np.array(v[1:4])[:, None]]))
        linenos.append(lineno)
    t = np.array(times, dtype=np.float64)
    _increasing(path, t, linenos)
    return t, np.array(poses, dtype=np.float64)


def interpolate_poses(times: FloatArray, poses: FloatArray, at: FloatArray) -> FloatArray:
    """Poses at the times ``at``: position linear, rotation along the geodesic
    (slerp) between the two neighbouring samples; NaN outside the trajectory."""
    from tauframe.core.geometry import rotation_matrix, rotation_vector

    out = np.full((len(at), 3, 4), np.nan)
    for n, t in enumerate(at):
        if not times[0] <= t <= times[-1]:
            continue
        j = int(min(max(np.searchsorted(times, t), 1), len(times) - 1))
        s = (t - times[j - 1]) / (times[j] - times[j - 1])
        Ra, Rb = poses[j - 1][:, :3], poses[j][:, :3]
        R = Ra @ rotation_matrix(s * rotation_vector(Ra.T @ Rb))
        out[n] = np.hstack([R, ((1 - s) * poses[j - 1][:, 3] + s * poses[j][:, 3])[:, None]])
    return out


def read_imu(path: Path) -> tuple[FloatArray, FloatArray]:
    """EuRoC ``imu0/data.csv``: times (s, from ns) and the gyro's rates (n, 3), rad/s,
    in the IMU's frame (``timestamp, w_x, w_y, w_z, a_x, a_y, a_z``)."""
    times, rates, linenos = [], [], []
    for lineno, fields in read_rows(path, ","):
        if len(fields) < 4:
            raise DataError(f"{path}:{lineno}: expected timestamp and 3 rates, got {len(fields)}")
        v = [_number(path, lineno, f, "a number") for f in fields[:4]]
        times.append(v[0] * 1e-9)
        rates.append(v[1:4])
        linenos.append(lineno)
    t = np.array(times, dtype=np.float64)
    _increasing(path, t, linenos)
    return t, np.array(rates, dtype=np.float64)


def mean_rate(times: FloatArray, rates: FloatArray, ta: float, tb: float) -> FloatArray | None:
    """Mean angular velocity over [ta, tb] (trapezoid rule on the samples, linearly
    interpolated at the ends), the rate that matches a flow measured over that
    interval; None where the samples do not cover it."""
    if not (times[0] <= ta < tb <= times[-1]):
        return None
    inner = (times > ta) & (times < tb)
    t = np.concatenate([[ta], times[inner], [tb]])
    w = np.stack([np.interp(t, times, rates[:, k]) for k in range(3)], axis=1)
    mean: FloatArray = np.trapezoid(w, t, axis=0) / (tb - ta)
    return mean


def read_sensor_yaml(path: Path) -> dict[str, Any]:
    """An ASL ``sensor.yaml``: ``T_BS`` (4x4, sensor to body) and, for a camera,
    ``intrinsics`` [fu, fv, cu, cv], ``distortion_coefficients`` and ``resolution``."""
    import yaml

    try:
        lines = path.read_text().splitlines()
        data = yaml.safe_load("\n".join(x for x in lines if not x.startswith("%")))
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        where = getattr(exc, "problem_mark", None)
        line = f":{where.line + 1}" if where is not None else ""
        raise DataError(
            f"{path}{line}: cannot read this sensor.yaml ({exc.__class__.__name__})"
        ) from None
    if not isinstance(data, dict):
        raise DataError(f"{path}: expected a mapping of sensor settings")
    out: dict[str, Any] = {}
    tbs = data.get("T_BS")
    if tbs is not None:
        values = tbs.get("data") if isinstance(tbs, dict) else tbs
        T = np.array(values, dtype=np.float64) if isinstance(values, list) else np.zeros(0)
        if T.size != 16 or not np.isfinite(T).all():
            raise DataError(f"{path}: T_BS: expected 16 finite numbers (4x4, row-major)")
        T = T.reshape(4, 4)
        if np.abs(T[:3, :3].T @ T[:3, :3] - np.eye(3)).max() > 1e-3:
            raise DataError(f"{path}: T_BS: its left 3x3 is not a rotation")
        out["T_BS"] = T
    for key, n in (("intrinsics", 4), ("distortion_coefficients", None), ("resolution", 2)):
        if key in data:
            values = data[key]
            ok = isinstance(values, list) and all(isinstance(x, int | float) for x in values)
            if not ok or (n is not None and len(values) != n):
                count = f"{n} numbers" if n is not None else "a list of numbers"
                raise DataError(f"{path}: {key}: expected {count}, got {values!r:.60}")
            out[key] = [float(x) for x in values]
    if "intrinsics" in out and min(out["intrinsics"][:2]) <= 0:
        raise DataError(f"{path}: intrinsics: focal lengths (fu, fv) must be > 0")
    return out


def read_calib(path: Path) -> tuple[float, float, float, float]:
    """(fx, fy, cx, cy) of the left camera from a KITTI calib.txt: the first line's
    3x4 projection matrix P0 = K [I | t]. A focal length that is not finite and
    positive, or a principal point that is not finite and >= 0, is refused here,
    naming the file and line; that the principal point lies inside the image is
    checked against the first frame's size (:func:`tauframe.core.types.camera_for`)."""
    from tauframe.core.types import intrinsics_problem

    P = read_numbers(path, None)
    if P.shape[1] < 12:
        raise DataError(f"{path}: expected a 3x4 projection matrix (12 numbers) per line")
    P0 = P[0, :12].reshape(3, 4)
    fx, fy, cx, cy = (float(v) for v in (P0[0, 0], P0[1, 1], P0[0, 2], P0[1, 2]))
    problem = intrinsics_problem(fx, fy, cx, cy, math.inf, math.inf)
    if problem is not None:
        raise DataError(f"{path}:1: P0: {problem}")
    return fx, fy, cx, cy
