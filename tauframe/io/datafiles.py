"""The files of a recording: image listing, timestamps, KITTI poses and calibration.

Core, not part of the replay plugin, because the replay platform and ``eval-tau``
(tauframe.analysis.groundtruth) read the same KITTI-style folders with the same rules.

Each reader checks what the replay relies on (finite numbers, the count per line,
increasing times, rotations that are rotations) and reports a problem as one
DataError line naming the file and line, so a bad recording fails before the
first frame rather than as a wrong tau in the middle of a run.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from tauframe.core.types import FloatArray
from tauframe.errors import DataError

IMAGE_SUFFIXES = {".png", ".jpg", ".jpeg", ".bmp", ".pgm", ".ppm", ".tif", ".tiff"}


def natural_key(path: Path) -> list[Any]:
    import re

    return [int(p) if p.isdigit() else p for p in re.split(r"(\d+)", path.name)]


def read_numbers(path: Path, per_line: int | None) -> FloatArray:
    rows: list[list[float]] = []
    for lineno, line in enumerate(path.read_text().splitlines(), 1):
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
