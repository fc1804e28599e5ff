"""A rows x cols grid of regions named ``r{row}c{col}`` (row 0 at the top).

For laws and analyses that need tau over the whole image, e.g. detecting the
floor or an obstacle ahead at a given height. ``x0..x1``/``y0..y1`` restrict the
grid to part of the image.
"""

from __future__ import annotations

from typing import ClassVar

from pydantic import BaseModel, ConfigDict, Field, model_validator

from tauframe.core.types import Roi
from tauframe.extend.hookspecs import Register, hookimpl


class GridConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    rows: int = Field(3, ge=1, le=32)
    cols: int = Field(3, ge=1, le=32)
    x0: float = Field(0.0, ge=0.0, le=1.0, description="left, fraction of the width")
    x1: float = Field(1.0, ge=0.0, le=1.0, description="right, fraction of the width")
    y0: float = Field(0.0, ge=0.0, le=1.0, description="top, fraction of the height")
    y1: float = Field(1.0, ge=0.0, le=1.0, description="bottom, fraction of the height")

    @model_validator(mode="after")
    def _check(self) -> GridConfig:
        if self.x0 >= self.x1:
            raise ValueError(f"x0 ({self.x0}) must be less than x1 ({self.x1})")
        if self.y0 >= self.y1:
            raise ValueError(f"y0 ({self.y0}) must be less than y1 ({self.y1})")
        return self


class Grid:
    name: ClassVar[str] = "grid"
    Config: ClassVar[type[BaseModel]] = GridConfig

    def __init__(self, config: GridConfig) -> None:
        self.config = config

    def regions(self, width: int, height: int) -> list[Roi]:
        c = self.config
        dx = (c.x1 - c.x0) * width / c.cols
        dy = (c.y1 - c.y0) * height / c.rows
        left, top = c.x0 * width, c.y0 * height
        return [
            Roi(f"r{i}c{j}", left + j * dx, top + i * dy, left + (j + 1) * dx, top + (i + 1) * dy)
            for i in range(c.rows)
            for j in range(c.cols)
        ]


@hookimpl
def register_rois(register: Register) -> None:
    register(Grid)
