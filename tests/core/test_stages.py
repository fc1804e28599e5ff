"""The table of stage kinds and what is derived from it; the open-loop platform base;
the camera rule the file and robot platforms share."""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import ClassVar

import numpy as np
import pytest
from pydantic import BaseModel, ConfigDict

from tauframe import OpenLoopPlatform
from tauframe.config.model import DEFAULTS, SECTIONS
from tauframe.config.overrides import section_defaults
from tauframe.config.settings import Intrinsics
from tauframe.core.stages import KINDS, STAGE_KINDS, class_problem
from tauframe.core.types import CameraModel, Command, Frame, camera_for, size_change
from tauframe.extend.registry import Registry
from tauframe.testing import check_platform


def test_stages_table_gives_the_sections_and_defaults(registry: Registry) -> None:
    assert list(KINDS) == [k.kind for k in STAGE_KINDS]
    assert {s: s for s in ("platform", "detector", "flow", "tau", "rois")} == SECTIONS
    assert DEFAULTS == {"detector": "orb", "flow": "pyrlk", "tau": "magnitude", "rois": "paper5"}
    assert section_defaults(registry)["controllers"] == {"balance": {"type": "tau_balancing"}}
    assert [k.section for k in STAGE_KINDS if k.perception] == ["detector", "flow", "tau", "rois"]


def test_stages_platform_methods_include_the_context_pair() -> None:
    assert set(KINDS["platform"].methods) == {
        "__enter__",
        "__exit__",
        "frames",
        "apply",
        "facts",
        "metrics",
    }
    assert KINDS["controller"].methods == ("rois", "command")


class Tiny(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    frames: int = 4


class Counting(OpenLoopPlatform):
    """The least open-loop platform: a Config and frames()."""

    name: ClassVar[str] = "counting"
    Config: ClassVar[type[BaseModel]] = Tiny

    def __init__(self, config: Tiny) -> None:
        self.config = config

    def frames(self) -> Iterator[Frame]:
        camera = CameraModel.from_hfov(32, 24, math.radians(60))
        for k in range(self.config.frames):
            yield Frame(k, k / 10, np.full((24, 32), 10 * k, np.uint8), camera)


def test_stages_open_loop_base_is_a_whole_platform() -> None:
    assert class_problem("platform", Counting) is None
    check_platform(Counting)
    p = Counting(Tiny())
    with p as entered:
        assert entered is p
        p.apply(Command(1.0, 0.5))
    assert p.facts() == {"type": "counting", "open_loop": True}
    assert p.metrics() == {}


def test_stages_open_loop_base_without_frames_is_refused() -> None:
    class NoFrames(OpenLoopPlatform):
        name: ClassVar[str] = "no_frames"
        Config: ClassVar[type[BaseModel]] = Tiny

    assert class_problem("platform", NoFrames) == "missing method(s) frames of a platform"


def test_stages_camera_intrinsics_else_hfov_at_the_frame_size() -> None:
    k = Intrinsics(fx=400.0, fy=410.0, cx=300.0, cy=200.0)
    assert camera_for(k, 60.0, 640, 480) == CameraModel(400.0, 410.0, 300.0, 200.0, 640, 480)
    assert camera_for(None, 90.0, 640, 480) == CameraModel.from_hfov(640, 480, math.pi / 2)
    assert camera_for(None, 90.0, 640, 480).fx == pytest.approx(320.0)


def test_stages_size_change_names_both_sizes() -> None:
    first = CameraModel.from_hfov(640, 480, 1.0)
    assert size_change(None, 320, 240) is None
    assert size_change(first, 640, 480) is None
    assert size_change(first, 320, 240) == "size 320x240 differs from the first frame's 640x480"
