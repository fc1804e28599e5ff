"""A regular grid of points instead of detected features.

Dense flow (``farneback``) has a value at every pixel, so it needs no corners: a grid
samples it evenly and gives every ROI a predictable number of readings. With pyrlk
it shows what feature selection buys (grid points on flat texture fail LK's
eigenvalue test). Re-detection refills the grid where the tracker's mask, i.e. no
live track nearby, allows.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from tauframe.core.types import FloatArray, Image
from tauframe.extend.hookspecs import Register, hookimpl

from .keypoints import allowed, empty


class GridConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    spacing_px: float = Field(16.0, gt=0.0, description="distance between grid points")
    margin_px: float = Field(8.0, ge=0.0, description="distance of the grid from the border")


class GridPoints:
    name: ClassVar[str] = "grid"
    Config: ClassVar[type[BaseModel]] = GridConfig

    def __init__(self, config: GridConfig) -> None:
        self.config = config
        self._cache: dict[tuple[int, int], FloatArray] = {}

    def _grid(self, width: int, height: int) -> FloatArray:
        key = (width, height)
        if key not in self._cache:
            c = self.config
            xs = np.arange(c.margin_px, width - c.margin_px, c.spacing_px)
            ys = np.arange(c.margin_px, height - c.margin_px, c.spacing_px)
            gx, gy = np.meshgrid(xs, ys)
            self._cache[key] = np.stack([gx.ravel(), gy.ravel()], axis=1)
        return self._cache[key]

    def detect(self, image: Image, mask: Image | None, max_points: int) -> FloatArray:
        if max_points <= 0:
            return empty()
        h, w = image.shape[:2]
        points = allowed(self._grid(w, h), mask, image.shape)
        if len(points) > max_points:
            # an even subsample, so a small budget still covers the whole allowed area
            pick = np.linspace(0, len(points) - 1, int(max_points)).round().astype(np.intp)
            points = points[np.unique(pick)]
        return points.copy()


@hookimpl
def register_detectors(register: Register) -> None:
    register(GridPoints)
