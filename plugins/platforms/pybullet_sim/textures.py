"""Wall textures generated from a seed: Bernoulli shapes, posters, realistic
materials (:mod:`.materials`), the user's images, or nothing.

Why generated and not shipped: the feature density of the environment is the
experiment's independent variable ("artificial environments with a precise feature
density"), so it must be a parameter, and a seed must reproduce the exact wall.
Textures are drawn in physical units (cells and posters in metres at ``px_per_m``)
so a density means the same thing on a 3 m wall and on a 30 m wall.

Reference: the paper's Gazebo walls carry 50 px shapes placed with p = 0.08 on a
grid over a 1920x1080 image; here the grid pitch is ``cell_m`` and each cell gets
a circle, square or triangle with probability ``p`` (shapes per m^2 = p / cell_m^2).
The defaults (p = 0.08, 0.1 m cells) are that image spread over a 3.84 m x 2.16 m
wall: 8 shapes per m^2 of 8.4 cm each.
"""

from __future__ import annotations

import math
from typing import Literal

import cv2
import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from tauframe.core.types import Image

from . import materials

Material = Literal["brick", "concrete", "wood", "doors", "posters", "photos"]
ALL_MATERIALS: tuple[Material, ...] = ("brick", "concrete", "wood", "doors", "posters", "photos")


class LightingConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    enabled: bool | None = Field(None, description="None: on for kind realistic only")
    gain: tuple[float, float] = Field((0.75, 1.1), description="per-wall brightness range")
    gradient: float = Field(0.3, ge=0.0, le=1.0, description="max brightness slope end to end")
    lamp_m: float = Field(4.0, ge=0.0, description="ceiling lamp spacing (0: none)")
    lamp_gain: float = Field(0.25, ge=0.0, le=1.0, description="extra light under a lamp")


class TextureConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    kind: Literal["bernoulli", "posters", "realistic", "images", "featureless"] = "bernoulli"
    p: float = Field(0.08, ge=0.0, le=1.0, description="bernoulli: probability of a shape per cell")
    cell_m: float = Field(0.1, gt=0.0, description="bernoulli: grid pitch and shape size, m")
    posters_per_m2: float = Field(0.6, ge=0.0, description="posters: mean count per m^2 of wall")
    poster_m: float = Field(0.3, gt=0.0, description="posters: side of a (square) poster, m")
    px_per_m: float = Field(100.0, ge=10.0, le=1000.0, description="texture resolution")
    background: int = Field(210, ge=0, le=255, description="wall grey level")
    ink: tuple[int, int] = Field((10, 90), description="grey range of shapes and posters")
    floor_grey: int = Field(120, ge=0, le=255, description="the (featureless) floor's grey")
    blank_walls: list[int] = Field(
        default_factory=list, description="wall indices (as in summary walls) left featureless"
    )
    materials: list[Material] = Field(
        default_factory=lambda: list(ALL_MATERIALS),
        min_length=1,
        description="realistic: the materials mixed along each wall",
    )
    segment_m: tuple[float, float] = Field(
        (2.0, 6.0), description="realistic: length range of one material's segment, m"
    )
    skirting_m: float = Field(0.12, ge=0.0, description="realistic: skirting board height")
    floor: Literal["plain", "tiles"] = Field("plain", description="tiles: a tiled floor (UV)")
    tile_m: float = Field(0.5, gt=0.0, description="floor tiles' side, m")
    paths: list[str] = Field(default_factory=list, description="images: image files")
    image_m: float | None = Field(
        None, gt=0.0, description="images: width of one image on the wall (None: wall height)"
    )
    lighting: LightingConfig = Field(default_factory=LightingConfig)

    def lit(self) -> bool:
        on = self.lighting.enabled
        return self.kind == "realistic" if on is None else on


def shape_density(cfg: TextureConfig) -> float:
    """Expected shapes (or posters) per square metre of wall, for facts and sweeps."""
    if cfg.kind == "bernoulli":
        return cfg.p / cfg.cell_m**2
    if cfg.kind == "posters":
        return cfg.posters_per_m2
    return 0.0


def wall_texture(cfg: TextureConfig, length_m: float, height_m: float, seed: int) -> Image:
    """A grey texture covering a whole wall face (rows = height, top row = top of wall)."""
    w, h = texture_size(cfg, length_m, height_m)
    img = np.full((h, w), cfg.background, np.uint8)
    rng = np.random.default_rng(seed)
    lo, hi = cfg.ink
    lo, hi = min(lo, hi), max(lo, hi)
    if cfg.kind == "bernoulli":
        _bernoulli(img, cfg, rng, lo, hi)
    elif cfg.kind == "posters":
        _posters(img, cfg, rng, lo, hi, length_m * height_m)
    elif cfg.kind == "realistic":
        img = materials.realistic(cfg, length_m, height_m, seed)
    elif cfg.kind == "images":
        img = materials.images(cfg, length_m, height_m, seed)
    if cfg.lit() and cfg.kind != "featureless":
        img = materials.light(img, cfg, length_m, seed)
    return img


def texture_size(cfg: TextureConfig, length_m: float, height_m: float) -> tuple[int, int]:
    """(width, height) in pixels of a wall's whole texture."""
    return texture_width(length_m * cfg.px_per_m), max(2, round(height_m * cfg.px_per_m))


def texture_width(px: float) -> int:
    """A texture width pybullet uploads intact: RGB rows must be a multiple of 4 bytes
    (OpenGL's default unpack alignment), else every row shears by the remainder."""
    return max(4, 4 * round(px / 4))


def _bernoulli(img: Image, cfg: TextureConfig, rng: np.random.Generator, lo: int, hi: int) -> None:
    h, w = img.shape
    cell = cfg.cell_m * cfg.px_per_m
    nx, ny = max(1, int(w // cell)), max(1, int(h // cell))
    hits = rng.random((ny, nx)) < cfg.p
    kinds = rng.integers(0, 3, (ny, nx))
    shades = rng.integers(lo, hi + 1, (ny, nx))
    half = 0.42 * cell
    for j, i in zip(*np.nonzero(hits), strict=True):
        cx, cy = (i + 0.5) * cell, (j + 0.5) * cell
        _shape(img, int(kinds[j, i]), cx, cy, half, int(shades[j, i]))


def _posters(
    img: Image, cfg: TextureConfig, rng: np.random.Generator, lo: int, hi: int, area: float
) -> None:
    h, w = img.shape
    n = int(rng.poisson(cfg.posters_per_m2 * area))
    side = cfg.poster_m * cfg.px_per_m
    for _ in range(n):
        cx = rng.uniform(side, max(side + 1, w - side))
        cy = rng.uniform(side, max(side + 1, h - side))
        scale = rng.uniform(0.7, 1.3)
        angle = rng.uniform(-0.3, 0.3)
        shade = int(rng.integers(lo, hi + 1))
        _square(img, cx, cy, side * scale / 2, angle, shade)
        # a few strokes of "writing" so a poster has inner corners, as a real note has
        for _ in range(int(rng.integers(1, 4))):
            x0 = cx + rng.uniform(-0.3, 0.1) * side * scale
            y0 = cy + rng.uniform(-0.3, 0.3) * side * scale
            length = rng.uniform(0.15, 0.3) * side * scale
            p0 = _fixed(x0, y0)
            p1 = _fixed(x0 + length, y0)
            thick = max(1, round(0.04 * side))
            cv2.line(img, p0, p1, cfg.background, thick, cv2.LINE_AA, 4)


_SHIFT = 4  # sub-pixel bits for OpenCV drawing: shapes are placed at real-valued centres


def _fixed(x: float, y: float) -> tuple[int, int]:
    return round(x * (1 << _SHIFT)), round(y * (1 << _SHIFT))


def _square(img: Image, cx: float, cy: float, half: float, angle: float, shade: int) -> None:
    c, s = math.cos(angle), math.sin(angle)
    corners = [(-half, -half), (half, -half), (half, half), (-half, half)]
    pts = np.array(
        [_fixed(cx + c * dx - s * dy, cy + s * dx + c * dy) for dx, dy in corners], np.int32
    )
    cv2.fillConvexPoly(img, pts, shade, cv2.LINE_AA, _SHIFT)


def _shape(img: Image, kind: int, cx: float, cy: float, half: float, shade: int) -> None:
    if kind == 0:
        centre = _fixed(cx, cy)
        cv2.circle(img, centre, round(half * (1 << _SHIFT)), shade, -1, cv2.LINE_AA, _SHIFT)
    elif kind == 1:
        _square(img, cx, cy, half, 0.0, shade)
    else:
        tri = [(cx, cy - half), (cx - half, cy + half), (cx + half, cy + half)]
        pts = np.array([_fixed(x, y) for x, y in tri], np.int32)
        cv2.fillConvexPoly(img, pts, shade, cv2.LINE_AA, _SHIFT)


def count_shapes(img: Image, background: int) -> int:
    """Connected blobs that differ from the background: what a density sweep measures."""
    mask = (np.abs(img.astype(np.int16) - background) > 40).astype(np.uint8)
    n, _ = cv2.connectedComponents(mask, connectivity=4)
    return int(n) - 1
