"""FAST corners: the cheapest detector (about a tenth of ORB's time at 640x480),
for re-detection on every frame or on small CPUs.

FAST returns every corner above the threshold, unranked; the strongest
``max_points`` by response are kept so the budget goes to the most trackable ones.
"""

from __future__ import annotations

from typing import ClassVar, Literal

import cv2
from pydantic import BaseModel, ConfigDict, Field

from tauframe.core.types import FloatArray, Image
from tauframe.extend.hookspecs import Register, hookimpl

from .keypoints import allowed, empty, strongest, to_points

_KINDS = {
    "5_8": cv2.FAST_FEATURE_DETECTOR_TYPE_5_8,
    "7_12": cv2.FAST_FEATURE_DETECTOR_TYPE_7_12,
    "9_16": cv2.FAST_FEATURE_DETECTOR_TYPE_9_16,
}


class FastConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    fast_threshold: int = Field(20, ge=1, le=255, description="FAST intensity threshold (as orb)")
    nonmax_suppression: bool = Field(True, description="keep only local maxima")
    neighbourhood: Literal["5_8", "7_12", "9_16"] = Field("9_16", description="FAST circle")


class FastDetector:
    name: ClassVar[str] = "fast"
    Config: ClassVar[type[BaseModel]] = FastConfig

    def __init__(self, config: FastConfig) -> None:
        self.config = config
        self._fast = cv2.FastFeatureDetector_create(
            threshold=config.fast_threshold,
            nonmaxSuppression=config.nonmax_suppression,
            type=_KINDS[config.neighbourhood],
        )

    def detect(self, image: Image, mask: Image | None, max_points: int) -> FloatArray:
        if max_points <= 0:
            return empty()
        keypoints = strongest(self._fast.detect(image, mask), int(max_points))
        kept: FloatArray = allowed(to_points(keypoints), mask, image.shape)[:max_points]
        return kept


@hookimpl
def register_detectors(register: Register) -> None:
    register(FastDetector)
