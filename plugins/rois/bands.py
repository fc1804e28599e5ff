"""N side-by-side vertical bands over a range of image rows.

A generalisation of the paper's layout for laws that want a finer (or coarser)
left-to-right profile of tau. With 3 or 5 bands the default names are the paper's
(``l c r``, ``fl l c r fr``), so the paper's steering laws run on them unchanged;
otherwise ``b0`` (leftmost) .. ``b{n-1}``. The default rows, the top 7.5/12 of the
image, are the paper's outer regions' and leave out the floor.
"""

from __future__ import annotations

from typing import Annotated, ClassVar

from pydantic import BaseModel, ConfigDict, Field, model_validator

from tauframe.core.types import Roi
from tauframe.extend.hookspecs import Register, hookimpl

RoiName = Annotated[str, Field(pattern=r"^[A-Za-z][A-Za-z0-9_]*$", max_length=32)]

PAPER_NAMES = {1: ["c"], 3: ["l", "c", "r"], 5: ["fl", "l", "c", "r", "fr"]}


def default_names(n: int) -> list[str]:
    return list(PAPER_NAMES.get(n, [f"b{i}" for i in range(n)]))


class BandsConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    n: int = Field(5, ge=1, le=64, description="number of bands, left to right")
    y0: float = Field(0.0, ge=0.0, le=1.0, description="top, fraction of the height")
    y1: float = Field(7.5 / 12, ge=0.0, le=1.0, description="bottom, fraction of the height")
    names: list[RoiName] | None = Field(None, description="left to right; default by n")

    @model_validator(mode="after")
    def _check(self) -> BandsConfig:
        if self.y0 >= self.y1:
            raise ValueError(f"y0 ({self.y0}) must be less than y1 ({self.y1})")
        if self.names is not None:
            if len(self.names) != self.n:
                raise ValueError(f"names: {len(self.names)} names for n = {self.n} bands")
            dups = sorted({x for x in self.names if self.names.count(x) > 1})
            if dups:
                raise ValueError(f"names: duplicate ROI names {', '.join(dups)}")
        return self


class Bands:
    name: ClassVar[str] = "bands"
    Config: ClassVar[type[BaseModel]] = BandsConfig

    def __init__(self, config: BandsConfig) -> None:
        self.config = config
        self.names = list(config.names) if config.names is not None else default_names(config.n)

    def regions(self, width: int, height: int) -> list[Roi]:
        c = self.config
        step = width / c.n
        return [
            Roi(name, i * step, c.y0 * height, (i + 1) * step, c.y1 * height)
            for i, name in enumerate(self.names)
        ]


@hookimpl
def register_rois(register: Register) -> None:
    register(Bands)
