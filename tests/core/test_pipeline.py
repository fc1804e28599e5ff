"""Building a pipeline from a config, its cross-section checks, and the frame loop."""

from __future__ import annotations

from types import TracebackType
from typing import Any, ClassVar

import pytest
from pydantic import BaseModel, ConfigDict
from tauframe.plugins.platforms.synthetic import SyntheticPlatform

from tauframe.config.model import validate
from tauframe.core.pipeline import FrameResult, Pipeline
from tauframe.core.types import Command, ControlState, Readings
from tauframe.errors import ConfigError
from tauframe.extend.hookspecs import hookimpl
from tauframe.extend.manager import build_plugin_manager
from tauframe.extend.registry import Registry, build_registry


class FixedConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    rois: list[str] = ["l", "r"]
    u: float = 0.125


class Fixed:
    """A throwaway law: a constant command, needing the ROIs it is told to."""

    name: ClassVar[str] = "fixed"
    Config: ClassVar[type[BaseModel]] = FixedConfig

    def __init__(self, config: FixedConfig) -> None:
        self.config = config

    def rois(self) -> set[str]:
        return set(self.config.rois)

    def command(self, readings: Readings, state: ControlState) -> Command:
        return Command(0.3, self.config.u, self.name, state.phase)


class Recording(SyntheticPlatform):
    """The synthetic platform, remembering what it was sent and whether it was closed."""

    name: ClassVar[str] = "recording"
    last: ClassVar[Recording | None] = None

    def __init__(self, config: Any) -> None:
        super().__init__(config)
        self.sent: list[Command] = []
        self.entered = self.exited = False
        Recording.last = self

    def __enter__(self) -> Recording:
        self.entered = True
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.exited = True

    def apply(self, command: Command) -> None:
        self.sent.append(command)


class Plugin:
    @hookimpl
    def register_controllers(self, register: Any) -> None:
        register(Fixed)

    @hookimpl
    def register_platforms(self, register: Any) -> None:
        register(Recording)


@pytest.fixture(scope="module")
def reg() -> Registry:
    return build_registry(build_plugin_manager(plugins=[("test-pipeline", Plugin())]))


PLATFORM = {"type": "recording", "frames": 8, "width": 160, "height": 120}


def config(reg: Registry, **sections: Any) -> Any:
    data = {
        "platform": PLATFORM,
        "rois": {"type": "paper5", "min_count": 3},
        "controllers": {"fixed": {"type": "fixed"}},
        "supervisor": {
            "redetect": {"max_features": 150, "min_tracks": 40},
            "sense_act": {"enabled": False},
            "rules": [{"when": "any", "use": "fixed"}],
        },
        **sections,
    }
    return validate(data, reg, "p.yaml")


def test_pipeline_runs_every_frame_and_sends_every_command(reg: Registry) -> None:
    got: list[FrameResult] = []
    pipeline = Pipeline(config(reg), reg, "p.yaml")
    assert pipeline.run(got.append) == 8
    platform = Recording.last
    assert platform is not None and platform.entered and platform.exited
    assert [r.frame.index for r in got] == list(range(8))
    assert [r.decision.command for r in got] == platform.sent
    assert got[0].redetected and len(got[0].flow) == 0  # nothing to track from yet
    assert all(len(r.flow) > 0 for r in got[1:])
    steered = [r.decision.command for r in got if r.decision.command.law == "fixed"]
    assert len(steered) >= 6
    assert all((c.v, c.u) == (0.3, 0.125) for c in steered)
    assert all(r.perception_ms > 0 for r in got)


def test_pipeline_max_frames_stops_early_and_closes_the_platform(reg: Registry) -> None:
    assert Pipeline(config(reg), reg).run(max_frames=3) == 3
    assert Recording.last is not None and Recording.last.exited
    assert len(Recording.last.sent) == 3


def test_pipeline_platform_is_closed_when_a_listener_fails(reg: Registry) -> None:
    def listener(result: FrameResult) -> None:
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError, match="disk full"):
        Pipeline(config(reg), reg).run(listener)
    assert Recording.last is not None and Recording.last.exited


@pytest.mark.parametrize(
    ("sections", "message"),
    [
        (
            {"controllers": {"fixed": {"type": "fixed", "rois": ["l", "zz"]}}},
            "p.yaml: controllers.fixed: ROI 'zz' is not in the layout (ROIs: fl, l, c, r, fr)",
        ),
        (
            {
                "supervisor": {
                    "rules": [{"when": "any", "use": "fixed"}, {"when": "turn", "use": "turner"}]
                }
            },
            "p.yaml: supervisor.rules.1.use: no controller named 'turner' (controllers: fixed)",
        ),
        (
            {"supervisor": {"classify": {"left": ["fl", "ll"]}}},
            "p.yaml: supervisor.classify.left: ROI 'll' is not in the layout",
        ),
        ({"controllers": {}}, "p.yaml: controllers: at least one controller is needed"),
    ],
)
def test_pipeline_cross_section_references_are_checked(
    reg: Registry, sections: dict[str, Any], message: str
) -> None:
    cfg = config(reg, **sections)
    with pytest.raises(ConfigError, match="^" + message.replace("(", r"\(").replace(")", r"\)")):
        Pipeline.check_only(cfg, reg, "p.yaml")
    with pytest.raises(ConfigError):
        Pipeline(cfg, reg, "p.yaml")


def test_pipeline_config_error_comes_before_opening_the_platform(reg: Registry) -> None:
    Recording.last = None
    cfg = config(reg, controllers={"fixed": {"type": "fixed", "rois": ["zz"]}})
    with pytest.raises(ConfigError, match="ROI 'zz'"):
        Pipeline(cfg, reg)
    assert Recording.last is None


def test_pipeline_regions_are_computed_once_per_image_size(reg: Registry) -> None:
    pipeline = Pipeline(config(reg), reg)
    a = pipeline.regions(160, 120)
    assert pipeline.regions(160, 120) is a
    b = pipeline.regions(320, 240)
    assert [r.x1 for r in b] == pytest.approx([2 * r.x1 for r in a])


def test_pipeline_layout_whose_names_change_with_size_is_an_error(registry: Registry) -> None:
    """Validation checks ROI names at 640x480; a layout that names its regions by pixel
    size must fail at the first frame of another size, not steer on missing ROIs."""
    from tauframe.core.types import Roi

    class BySizeConfig(BaseModel):
        model_config = ConfigDict(extra="forbid", frozen=True)

    class BySize:
        name = "by_size"
        Config = BySizeConfig

        def __init__(self, config: Any) -> None:
            pass

        def regions(self, width: int, height: int) -> list[Roi]:
            return [
                Roi(f"w{width}", 0, 0, width / 2, height),
                Roi("r", width / 2, 0, width, height),
            ]

    class Plugin:
        @staticmethod
        @hookimpl
        def register_rois(register: Any) -> None:
            register(BySize)

    reg = build_registry(build_plugin_manager(plugins=[("by-size", Plugin)]))
    data = {
        "platform": {"type": "synthetic", "frames": 3, "width": 320, "height": 240},
        "rois": {"type": "by_size", "min_count": 1},
        "controllers": {
            "b": {"type": "tau_balancing", "pairs": [{"left": "w640", "right": "r", "k": 0.1}]}
        },
    }
    pipeline = Pipeline(validate(data, reg, "t.yaml"), reg, "t.yaml")
    with pytest.raises(
        ConfigError, match=r"t.yaml: rois: at 320x240 the layout gives ROIs r, w320"
    ):
        pipeline.run()
