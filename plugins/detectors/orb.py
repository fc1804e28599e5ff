"""ORB corners (the paper's detector): FAST keypoints on an image pyramid, ranked by
the Harris score.

Parameter names shared with the other detectors (``fast_threshold`` with ``fast``)
mean the same thing, so ``--set detector.type=fast`` keeps a config valid.
"""

from __future__ import annotations

from typing import ClassVar, Literal

import cv2
from pydantic import BaseModel, ConfigDict, Field

from tauframe.core.types import FloatArray, Image
from tauframe.extend.hookspecs import Register, hookimpl

from .keypoints import allowed, empty, to_points


class OrbConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    scale_factor: float = Field(1.2, gt=1.0, description="pyramid decimation ratio")
    n_levels: int = Field(8, ge=1, description="pyramid levels")
    edge_threshold: int = Field(31, ge=0, description="border without features, px")
    fast_threshold: int = Field(20, ge=1, description="FAST intensity threshold")
    patch_size: int = Field(31, ge=2, description="patch of the orientation/descriptor")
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

    def detect(self, image: Image, mask: Image | None, max_points: int) -> FloatArray:
        if max_points <= 0:
            return empty()
        self._orb.setMaxFeatures(int(max_points))
        points = allowed(to_points(self._orb.detect(image, mask)), mask, image.shape)
        kept: FloatArray = points[:max_points]
        return kept


@hookimpl
def register_detectors(register: Register) -> None:
    register(OrbDetector)
