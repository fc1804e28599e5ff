"""Dense Farneback flow, sampled at the tracked points.

Dense flow needs no corners, so it pairs with the ``grid`` detector; on detected
features it is a cross-check of pyrlk. It costs ~40 ms per 640x480 frame on one
core (about 15x pyrlk at 300 points), which is why it is not the default.
Parameter names follow pyrlk's where the meaning is shared (``win_size``,
``max_level`` = levels above the base, ``max_iter``, ``fb_max_px``), so
``--set flow.type=farneback`` keeps a pyrlk config valid.
"""

from __future__ import annotations

from typing import ClassVar, Literal

import cv2
import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from tauframe.core.types import BoolArray, FloatArray, Image
from tauframe.extend.hookspecs import Register, hookimpl


class FarnebackConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    pyr_scale: float = Field(0.5, gt=0.0, lt=1.0, description="pyramid scale per level")
    max_level: int = Field(2, ge=0, le=16, description="pyramid levels above the base")
    win_size: int = Field(15, ge=3, le=255, description="averaging window, px")
    max_iter: int = Field(3, ge=1, le=100, description="iterations per pyramid level")
    poly_n: Literal[5, 7] = Field(5, description="pixel neighbourhood of the polynomial fit")
    poly_sigma: float = Field(1.2, gt=0.0, description="Gaussian of the polynomial fit")
    gaussian: bool = Field(False, description="Gaussian instead of box averaging window")
    fb_max_px: float | None = Field(
        None, gt=0.0, description="forward-backward error limit (doubles the cost); null: off"
    )


def sample(field: FloatArray, points: FloatArray) -> FloatArray:
    """Bilinear interpolation of an (H, W, C) field (H, W >= 2) at (N, 2) points (x, y),
    clamped to the image; exact in float64, where cv2.remap rounds positions to
    1/32 px. Non-finite points get the value at (0, 0); callers mark them invalid."""
    h, w = field.shape[:2]
    x = np.clip(np.nan_to_num(points[:, 0], nan=0.0), 0.0, w - 1.0)
    y = np.clip(np.nan_to_num(points[:, 1], nan=0.0), 0.0, h - 1.0)
    x0 = np.minimum(x.astype(np.intp), w - 2)
    y0 = np.minimum(y.astype(np.intp), h - 2)
    fx = (x - x0)[:, None]
    fy = (y - y0)[:, None]
    top = field[y0, x0] * (1 - fx) + field[y0, x0 + 1] * fx
    bottom = field[y0 + 1, x0] * (1 - fx) + field[y0 + 1, x0 + 1] * fx
    out: FloatArray = (top * (1 - fy) + bottom * fy).astype(np.float64)
    return out


def inside(points: FloatArray, shape: tuple[int, ...]) -> BoolArray:
    h, w = shape[:2]
    x, y = points[:, 0], points[:, 1]
    ok: BoolArray = np.isfinite(points).all(axis=1) & (x >= 0) & (x <= w - 1)
    ok &= (y >= 0) & (y <= h - 1)
    return ok


class Farneback:
    name: ClassVar[str] = "farneback"
    Config: ClassVar[type[BaseModel]] = FarnebackConfig

    def __init__(self, config: FarnebackConfig) -> None:
        self.config = config

    def dense(self, prev: Image, image: Image) -> FloatArray:
        """The (H, W, 2) flow field from ``prev`` to ``image`` in px per frame."""
        c = self.config
        flags = cv2.OPTFLOW_FARNEBACK_GAUSSIAN if c.gaussian else 0
        flow = cv2.calcOpticalFlowFarneback(
            prev,
            image,
            None,
            c.pyr_scale,
            c.max_level + 1,
            c.win_size,
            c.max_iter,
            c.poly_n,
            c.poly_sigma,
            flags,
        )
        field: FloatArray = np.asarray(flow)
        return field

    def track(self, prev: Image, image: Image, points: FloatArray) -> tuple[FloatArray, BoolArray]:
        if len(points) == 0:
            return np.zeros((0, 2)), np.zeros(0, bool)
        p0 = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        valid = inside(p0, image.shape)
        p1 = p0 + sample(self.dense(prev, image), p0)
        valid &= inside(p1, image.shape)
        if self.config.fb_max_px is not None:
            back = p1 + sample(self.dense(image, prev), p1)
            valid &= np.abs(back - p0).max(axis=1) < self.config.fb_max_px
        return p1, valid


@hookimpl
def register_flow(register: Register) -> None:
    register(Farneback)
