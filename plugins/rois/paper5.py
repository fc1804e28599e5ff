"""The paper's five regions, at the reference code's fractions of the image.

Far-left x 0-3/12, y 0-7.5/12; left x 3/12-5/12, y 1/12-7/12; centre x 5.5/12-6.5/12,
y 3/12-6/12; right and far-right mirrored. The lower part of the image (mostly
floor, whose tau says nothing about the walls) is left out, and the centre region
is small because features near the focus of expansion have tiny, noisy flow.
"""

from __future__ import annotations

from typing import ClassVar

from pydantic import BaseModel, ConfigDict

from tauframe.core.types import Roi
from tauframe.extend.hookspecs import Register, hookimpl

#: name -> (x0, y0, x1, y1) as fractions of width and height
PAPER5 = {
    "fl": (0.0, 0.0, 3 / 12, 7.5 / 12),
    "l": (3 / 12, 1 / 12, 5 / 12, 7 / 12),
    "c": (5.5 / 12, 3 / 12, 6.5 / 12, 6 / 12),
    "r": (7 / 12, 1 / 12, 9 / 12, 7 / 12),
    "fr": (9 / 12, 0.0, 1.0, 7.5 / 12),
}


def scaled(name: str, box: tuple[float, float, float, float], width: int, height: int) -> Roi:
    """A region given in fractions of the image, in pixels."""
    x0, y0, x1, y1 = box
    return Roi(name, x0 * width, y0 * height, x1 * width, y1 * height)


class Paper5Config(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Paper5:
    name: ClassVar[str] = "paper5"
    Config: ClassVar[type[BaseModel]] = Paper5Config

    def __init__(self, config: BaseModel) -> None:
        self.config = config

    def regions(self, width: int, height: int) -> list[Roi]:
        return [scaled(n, box, width, height) for n, box in PAPER5.items()]


@hookimpl
def register_rois(register: Register) -> None:
    register(Paper5)
