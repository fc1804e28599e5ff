"""ORB corners (the paper's detector): FAST keypoints on an image pyramid, ranked by
the Harris score.

Parameter names shared with the other detectors (``fast_threshold`` with ``fast``)
mean the same thing, so ``--set detector.type=fast`` keeps a config valid.
"""

from __future__ import annotations

import math
from typing import ClassVar, Literal

import cv2
from pydantic import BaseModel, ConfigDict, Field

from tauframe.core.types import FloatArray, Image
from tauframe.errors import ConfigError
from tauframe.extend.hookspecs import Register, hookimpl

from .keypoints import allowed, empty, to_points


class OrbConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    scale_factor: float = Field(1.2, gt=1.0, le=4.0, description="pyramid decimation ratio")
    n_levels: int = Field(8, ge=1, le=32, description="pyramid levels")
    edge_threshold: int = Field(31, ge=0, le=1024, description="border without features, px")
    fast_threshold: int = Field(20, ge=1, le=255, description="FAST intensity threshold")
    patch_size: int = Field(31, ge=2, le=1024, description="patch of the orientation/descriptor")
    score: Literal["harris", "fast"] = Field("harris", description="keypoint ranking")


class OrbDetector:
    name: ClassVar[str] = "orb"
    Config: ClassVar[type[BaseModel]] = OrbConfig

    def __init__(self, config: OrbConfig) -> None:
        self.config = config
        score = cv2.ORB_HARRIS_SCORE if config.score == "harris" else cv2.ORB_FAST_SCORE
        self._orb = cv2.ORB_create(
            nfeatures=500,
            scaleFactor=config.scale_factor,
            nlevels=config.n_levels,
            edgeThreshold=config.edge_threshold,
            fastThreshold=config.fast_threshold,
            patchSize=config.patch_size,
            scoreType=score,
        )
        self._checked = (0, 0)  # the image size check_levels passed

    def detect(self, image: Image, mask: Image | None, max_points: int) -> FloatArray:
        if max_points <= 0:
            return empty()
        h, w = image.shape[:2]
        if (w, h) != self._checked:
            check_levels(self.config, w, h)
            self._checked = (w, h)
        self._orb.setMaxFeatures(int(max_points))
        points = allowed(to_points(self._orb.detect(image, mask)), mask, image.shape)
        kept: FloatArray = points[:max_points]
        return kept


def max_levels(scale_factor: float, width: int, height: int) -> int:
    """The most pyramid levels whose smallest image still rounds to a pixel."""
    return 1 + int(math.log(2 * min(width, height)) / math.log(scale_factor))


def check_levels(config: OrbConfig, width: int, height: int) -> None:
    """OpenCV asserts (deep in resize) when a pyramid level rounds to no pixels; which
    level that is depends on the image, so it is checked at the first image."""
    most = max_levels(config.scale_factor, width, height)
    if config.n_levels > most:
        raise ConfigError(
            [
                f"detector.n_levels: {config.n_levels} levels at scale_factor"
                f" {config.scale_factor:g} shrink a {width}x{height} image below one pixel;"
                f" at most {most} here (or a smaller scale_factor)"
            ]
        )


@hookimpl
def register_detectors(register: Register) -> None:
    register(OrbDetector)
