"""Every registered stage, built-in or third-party, against tauframe.testing's checks,
and the checks themselves against stages that break each promise."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any, ClassVar

import cv2
import numpy as np
import pytest
from pydantic import BaseModel, ConfigDict
from tauframe.plugins.detectors.fast import FastConfig, FastDetector
from tauframe.plugins.detectors.grid import GridPoints
from tauframe.plugins.flow.pyrlk import PyrLK, PyrLKConfig
from tauframe.plugins.platforms.replay import ReplayConfig, ReplayPlatform
from tauframe.plugins.platforms.synthetic import SyntheticConfig, SyntheticPlatform

from tauframe.core.synthetic import make_texture
from tauframe.core.types import BoolArray, Command, FloatArray, Frame, Image, Roi
from tauframe.extend.manager import build_plugin_manager
from tauframe.extend.registry import Registry, build_registry
from tauframe.testing import check_class, check_platform, check_stage, needs_config

# the same source as the `registry` fixture, read at collection time to name each case
_STAGES = sorted((s.kind, s.name) for s in build_registry(build_plugin_manager()))
#: platforms opened with their defaults here; the others need files (replay, rosbag:
#: their runs are below and in test_ros_rosbag), a simulator (pybullet: below, `sim`)
#: or a robot (jackal), so this test checks their classes only
OPEN_WITH_DEFAULTS = {"synthetic"}


@pytest.mark.parametrize(("kind", "name"), _STAGES, ids=[f"{k}:{n}" for k, n in _STAGES])
def test_conformance_registered_stage(registry: Registry, kind: str, name: str) -> None:
    cls = registry.get(kind, name).cls
    if kind == "platform" and name not in OPEN_WITH_DEFAULTS:
        check_class(kind, cls)
        return
    missing = needs_config(cls)
    if missing:
        pytest.skip(f"Config requires {', '.join(missing)}: give {name} an example_config")
    check_stage(kind, cls)


def test_conformance_replay_short_run(tmp_path: Path) -> None:
    for k in range(4):
        cv2.imwrite(str(tmp_path / f"{k:04d}.png"), make_texture(64, 48, k))
    check_platform(ReplayPlatform, ReplayConfig(path=str(tmp_path)))


@pytest.mark.sim
def test_conformance_pybullet_short_run() -> None:
    pytest.importorskip("pybullet")
    from tauframe.plugins.platforms.pybullet_sim.platform import PybulletConfig, PybulletPlatform

    check_platform(PybulletPlatform, PybulletConfig(max_time_s=1.0), frames=2)


def test_conformance_grid_detector() -> None:
    """Until its entry point is installed the grid detector is not in `registry`."""
    check_stage("detector", GridPoints)


class _Cfg(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class NoMask(FastDetector):
    name: ClassVar[str] = "no_mask"
    Config: ClassVar[type[BaseModel]] = FastConfig

    def detect(self, image: Image, mask: Image | None, max_points: int) -> FloatArray:
        return super().detect(image, None, max_points)


class Outside(FastDetector):
    name: ClassVar[str] = "outside"
    Config: ClassVar[type[BaseModel]] = FastConfig

    def detect(self, image: Image, mask: Image | None, max_points: int) -> FloatArray:
        shift = np.array([0.0, image.shape[0]])
        return super().detect(image, mask, max_points) + shift


class IntPoints(FastDetector):
    name: ClassVar[str] = "int_points"
    Config: ClassVar[type[BaseModel]] = FastConfig

    def detect(self, image: Image, mask: Image | None, max_points: int) -> Any:
        return super().detect(image, mask, max_points).astype(int)


class Still(PyrLK):
    name: ClassVar[str] = "still"
    Config: ClassVar[type[BaseModel]] = PyrLKConfig

    def track(self, prev: Image, image: Image, points: FloatArray) -> tuple[FloatArray, BoolArray]:
        return points.copy(), np.ones(len(points), bool)


class IntValid(PyrLK):
    name: ClassVar[str] = "int_valid"
    Config: ClassVar[type[BaseModel]] = PyrLKConfig

    def track(self, prev: Image, image: Image, points: FloatArray) -> Any:
        new, valid = super().track(prev, image, points)
        return new, valid.astype(np.uint8)


class Raising(PyrLK):
    name: ClassVar[str] = "raising"
    Config: ClassVar[type[BaseModel]] = PyrLKConfig

    def track(self, prev: Image, image: Image, points: FloatArray) -> tuple[FloatArray, BoolArray]:
        raise RuntimeError("boom")


class Loose(FastDetector):
    class LooseConfig(BaseModel):
        model_config = ConfigDict(frozen=True)

    name: ClassVar[str] = "loose"
    Config: ClassVar[type[BaseModel]] = LooseConfig


class Required(FastDetector):
    class RequiredConfig(BaseModel):
        model_config = ConfigDict(extra="forbid", frozen=True)
        threshold: int

    name: ClassVar[str] = "required"
    Config: ClassVar[type[BaseModel]] = RequiredConfig


class Negative:
    name: ClassVar[str] = "negative"
    Config: ClassVar[type[BaseModel]] = _Cfg

    def __init__(self, config: BaseModel) -> None:
        pass

    def estimate(self, flow: Any, camera: Any, omega: Any) -> Any:
        from tauframe.core.types import TauField

        return TauField(flow.ids, flow.points, -np.ones(len(flow)))


class Overlapping:
    name: ClassVar[str] = "overlapping"
    Config: ClassVar[type[BaseModel]] = _Cfg

    def __init__(self, config: BaseModel) -> None:
        pass

    def regions(self, width: int, height: int) -> list[Roi]:
        return [Roi("a", 0, 0, width / 2, height), Roi("a", width / 2, 0, width + 1, height)]


class NanController:
    name: ClassVar[str] = "nan"
    Config: ClassVar[type[BaseModel]] = _Cfg

    def __init__(self, config: BaseModel) -> None:
        pass

    def rois(self) -> set[str]:
        return {"l", "r"}

    def command(self, readings: Any, state: Any) -> Command:
        left, right = readings["l"].value, readings["r"].value
        u = float("nan") if left is None or right is None else left - right
        return Command(0.5, u)


TINY = SyntheticConfig(frames=6, width=64, height=48)


class Backwards(SyntheticPlatform):
    name: ClassVar[str] = "backwards"
    example_config: ClassVar[dict[str, Any]] = TINY.model_dump()

    def frames(self) -> Iterator[Frame]:
        for f in super().frames():
            yield Frame(f.index, -f.t, f.image, f.camera)


class Colour(SyntheticPlatform):
    name: ClassVar[str] = "colour"
    example_config: ClassVar[dict[str, Any]] = TINY.model_dump()

    def frames(self) -> Iterator[Frame]:
        for f in super().frames():
            yield Frame(f.index, f.t, np.dstack([f.image] * 3), f.camera)


class Swallowing(SyntheticPlatform):
    name: ClassVar[str] = "swallowing"
    example_config: ClassVar[dict[str, Any]] = TINY.model_dump()

    def __exit__(self, *exc_info: object) -> bool:
        return True


class Empty(SyntheticPlatform):
    name: ClassVar[str] = "empty"
    example_config: ClassVar[dict[str, Any]] = TINY.model_dump()

    def frames(self) -> Iterator[Frame]:
        return iter(())


BROKEN = [
    ("detector", NoMask, r"put \d+ of \d+ points where the mask is 0"),
    ("detector", Outside, r"points outside the 320x240 image"),
    ("detector", IntPoints, r"dtype int64; expected float"),
    ("detector", Loose, r'extra="forbid"'),
    ("detector", Required, r"Config\(\) fails without arguments \(threshold.*example_config"),
    ("flow", Still, r"recovered a \(1.6, -0.8\) px shift with median error 1.7\d\d px"),
    ("flow", IntValid, r"returned valid \(\d+,\) uint8; expected \(\d+,\) bool"),
    ("flow", Raising, r"track\(\) raised RuntimeError: boom"),
    ("tau", Negative, r"non-finite or non-positive tau"),
    ("rois", Overlapping, r"duplicate names \['a', 'a'\]"),
    ("controller", NanController, r"with all-None readings \(sense\) gave v=0.5, u=nan"),
    ("platform", Backwards, r"frame 1: time -0.0333\d* does not follow the last one's -0.0"),
    ("platform", Colour, r"frame 0: image is uint8 \(48, 64, 3\); expected a 2-D uint8"),
    ("platform", Swallowing, r"__exit__ swallowed an error raised in the run"),
    ("platform", Empty, r"frames\(\) yielded no frame"),
]


@pytest.mark.parametrize(("kind", "cls", "message"), BROKEN, ids=[c.__name__ for _, c, _ in BROKEN])
def test_conformance_check_names_the_broken_promise(kind: str, cls: type, message: str) -> None:
    with pytest.raises(AssertionError, match=message):
        check_stage(kind, cls)


def test_conformance_unknown_kind_is_an_error() -> None:
    with pytest.raises(ValueError, match="unknown stage kind 'detectors'"):
        check_stage("detectors", FastDetector)


class Columns:
    """A layout whose Config has a required field, checked through example_config."""

    class ColumnsConfig(BaseModel):
        model_config = ConfigDict(extra="forbid", frozen=True)
        n: int

    name: ClassVar[str] = "columns"
    Config: ClassVar[type[BaseModel]] = ColumnsConfig
    example_config: ClassVar[dict[str, Any]] = {"n": 3}

    def __init__(self, config: Any) -> None:
        self.n = config.n

    def regions(self, width: int, height: int) -> list[Roi]:
        step = width / self.n
        return [Roi(f"c{i}", i * step, 0, (i + 1) * step, height) for i in range(self.n)]


def test_conformance_uses_example_config_for_required_fields() -> None:
    assert needs_config(Columns) == []
    check_stage("rois", Columns)
    assert needs_config(Required) == ["threshold"]


class Closing(SyntheticPlatform):
    """Counts how often it was left, and how (to see __exit__ runs on a failed run)."""

    name: ClassVar[str] = "closing"
    example_config: ClassVar[dict[str, Any]] = TINY.model_dump()
    exits: ClassVar[list[type[BaseException] | None]] = []

    def __exit__(self, exc_type: type[BaseException] | None, *rest: object) -> None:
        Closing.exits.append(exc_type)


def test_conformance_platform_run_leaves_the_platform_even_on_error() -> None:
    Closing.exits.clear()
    check_stage("platform", Closing)
    assert len(Closing.exits) == 2 and Closing.exits[0] is None
    assert Closing.exits[1] is not None and Closing.exits[1].__name__ == "_Probe"
