"""Shi-Tomasi corners (cv2.goodFeaturesToTrack): the minimum-eigenvalue score that
pyramidal LK's own acceptance test uses, so its corners are the ones LK tracks best.

``min_distance_px`` spaces the new corners from each other; the tracker's
``supervisor.redetect.min_distance_px`` spaces them from live tracks.
"""

from __future__ import annotations

from typing import ClassVar

import cv2
import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from tauframe.core.types import FloatArray, Image
from tauframe.extend.hookspecs import Register, hookimpl

from .keypoints import allowed, empty


class ShiTomasiConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    quality_level: float = Field(
        0.01, gt=0.0, lt=1.0, description="fraction of the best corner's score to accept"
    )
    min_distance_px: float = Field(7.0, ge=0.0, description="between new corners")
    block_size: int = Field(3, ge=1, le=255, description="covariance window, px")
    use_harris: bool = Field(False, description="Harris score instead of min eigenvalue")
    harris_k: float = Field(0.04, gt=0.0, description="Harris free parameter")


class ShiTomasiDetector:
    name: ClassVar[str] = "shi_tomasi"
    Config: ClassVar[type[BaseModel]] = ShiTomasiConfig

    def __init__(self, config: ShiTomasiConfig) -> None:
        self.config = config

    def detect(self, image: Image, mask: Image | None, max_points: int) -> FloatArray:
        if max_points <= 0:  # OpenCV reads maxCorners <= 0 as "no limit"
            return empty()
        c = self.config
        corners = cv2.goodFeaturesToTrack(
            image,
            maxCorners=int(max_points),
            qualityLevel=c.quality_level,
            minDistance=c.min_distance_px,
            mask=mask,
            blockSize=c.block_size,
            useHarrisDetector=c.use_harris,
            k=c.harris_k,
        )
        if corners is None:
            return empty()
        points = np.asarray(corners, dtype=np.float64).reshape(-1, 2)
        kept: FloatArray = allowed(points, mask, image.shape)[:max_points]
        return kept


@hookimpl
def register_detectors(register: Register) -> None:
    register(ShiTomasiDetector)
