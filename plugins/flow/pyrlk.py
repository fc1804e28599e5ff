"""Pyramidal Lucas-Kanade with an optional forward-backward check (as lk_track.py).

The check tracks the result back into the previous image and rejects a point that
does not return to within ``fb_max_px`` (largest coordinate error, as lk_track.py):
LK converges confidently onto the wrong place at occlusions and repeated texture,
and its own status flag does not see it. It doubles the cost of tracking.
"""

from __future__ import annotations

from typing import ClassVar

import cv2
import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from tauframe.core.types import BoolArray, FloatArray, Image
from tauframe.extend.hookspecs import Register, hookimpl


class PyrLKConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    win_size: int = Field(21, ge=3, le=255, description="square search window, px")
    max_level: int = Field(3, ge=0, le=16, description="pyramid levels above the base")
    max_iter: int = Field(30, ge=1, le=10_000, description="iterations per pyramid level at most")
    epsilon: float = Field(0.01, gt=0.0, description="stop when an update is below this, px")
    fb_max_px: float | None = Field(
        1.0, gt=0.0, description="forward-backward error limit; null disables the check"
    )
    min_eig_threshold: float = Field(
        1e-4, ge=0.0, description="reject windows whose gradient matrix is this flat"
    )


def lk_params(config: PyrLKConfig) -> dict[str, object]:
    """The keyword arguments of cv2.calcOpticalFlowPyrLK, built once per stage rather
    than per frame."""
    return {
        "winSize": (config.win_size, config.win_size),
        "maxLevel": config.max_level,
        "criteria": (
            cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT,
            config.max_iter,
            config.epsilon,
        ),
        "minEigThreshold": config.min_eig_threshold,
    }


class PyrLK:
    name: ClassVar[str] = "pyrlk"
    Config: ClassVar[type[BaseModel]] = PyrLKConfig

    def __init__(self, config: PyrLKConfig) -> None:
        self.config = config
        self._params = lk_params(config)

    def track(self, prev: Image, image: Image, points: FloatArray) -> tuple[FloatArray, BoolArray]:
        if len(points) == 0:
            return np.zeros((0, 2)), np.zeros(0, bool)
        p0 = np.ascontiguousarray(points, dtype=np.float32).reshape(-1, 1, 2)
        p1, status, _ = cv2.calcOpticalFlowPyrLK(prev, image, p0, None, **self._params)
        valid: BoolArray = status.reshape(-1) != 0
        if self.config.fb_max_px is not None:
            back, status_b, _ = cv2.calcOpticalFlowPyrLK(image, prev, p1, None, **self._params)
            fb = np.abs(back - p0).reshape(-1, 2).max(axis=1)
            valid &= (status_b.reshape(-1) != 0) & (fb < self.config.fb_max_px)
        return p1.reshape(-1, 2).astype(np.float64), valid


@hookimpl
def register_flow(register: Register) -> None:
    register(PyrLK)
