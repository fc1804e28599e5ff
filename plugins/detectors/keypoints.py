"""Helpers the built-in detectors share (not a plugin: it registers nothing).

Every built-in detector funnels its result through :func:`allowed` (the tracker's
own mask rule) so the mask contract holds exactly at the returned position,
whatever the OpenCV call did at coarser pyramid levels.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import cv2
import numpy as np

from tauframe.core.tracker import allowed
from tauframe.core.types import FloatArray

__all__ = ["allowed", "empty", "strongest", "to_points"]


def empty() -> FloatArray:
    return np.zeros((0, 2))


def to_points(keypoints: Sequence[Any]) -> FloatArray:
    """cv2.KeyPoint list -> (N, 2) float64, in C (a Python loop costs ~60 us at 300)."""
    if not keypoints:
        return empty()
    pts: FloatArray = np.asarray(cv2.KeyPoint_convert(keypoints), dtype=np.float64)
    return pts.reshape(-1, 2)


def strongest(keypoints: Sequence[Any], n: int) -> Sequence[Any]:
    """The ``n`` keypoints with the highest response (FAST returns them unranked)."""
    if len(keypoints) <= n:
        return keypoints
    response = np.fromiter((k.response for k in keypoints), np.float64, len(keypoints))
    order = np.argsort(-response, kind="stable")[:n]
    return [keypoints[i] for i in order]
