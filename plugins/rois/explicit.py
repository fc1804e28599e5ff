"""Named rectangles given in normalised image coordinates (0..1, y down).

Any number of regions of any shape, possibly overlapping (a feature then counts
in each). Checked at load time, so a bad rectangle is a one-line config error
naming it rather than an empty region at run time.
"""

from __future__ import annotations

from typing import Annotated, ClassVar

from pydantic import BaseModel, ConfigDict, Field, model_validator

from tauframe.core.types import Roi
from tauframe.extend.hookspecs import Register, hookimpl

RoiName = Annotated[str, Field(pattern=r"^[A-Za-z][A-Za-z0-9_]*$", max_length=32)]


class Rect(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    name: RoiName
    x0: float = Field(ge=0.0, le=1.0)
    y0: float = Field(ge=0.0, le=1.0)
    x1: float = Field(ge=0.0, le=1.0)
    y1: float = Field(ge=0.0, le=1.0)

    @model_validator(mode="after")
    def _ordered(self) -> Rect:
        if self.x0 >= self.x1:
            raise ValueError(f"x0 ({self.x0}) must be less than x1 ({self.x1}) in {self.name!r}")
        if self.y0 >= self.y1:
            raise ValueError(f"y0 ({self.y0}) must be less than y1 ({self.y1}) in {self.name!r}")
        return self


class ExplicitConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    regions: list[Rect] = Field(description="name, x0, y0, x1, y1 (0..1)")

    @model_validator(mode="after")
    def _unique(self) -> ExplicitConfig:
        if not self.regions:
            raise ValueError("regions: at least one region is needed")
        names = [r.name for r in self.regions]
        dups = sorted({n for n in names if names.count(n) > 1})
        if dups:
            raise ValueError(f"duplicate ROI names {', '.join(dups)}")
        return self


class Explicit:
    name: ClassVar[str] = "explicit"
    Config: ClassVar[type[BaseModel]] = ExplicitConfig
    #: what tauframe.testing's conformance checks build it with (regions is required)
    example_config: ClassVar[dict[str, object]] = {
        "regions": [
            {"name": "left", "x0": 0.0, "y0": 0.2, "x1": 0.4, "y1": 0.8},
            {"name": "right", "x0": 0.6, "y0": 0.2, "x1": 1.0, "y1": 0.8},
        ]
    }

    def __init__(self, config: ExplicitConfig) -> None:
        self.config = config

    def regions(self, width: int, height: int) -> list[Roi]:
        return [
            Roi(r.name, r.x0 * width, r.y0 * height, r.x1 * width, r.y1 * height)
            for r in self.config.regions
        ]


@hookimpl
def register_rois(register: Register) -> None:
    register(Explicit)
