"""A camera flying at a textured plane with exact ground truth (open loop).

What ``make demo`` runs on a machine with nothing but tauframe installed, and what
the benchmark and the perception tests measure against: every pixel's true tau is
known, so tau errors are errors of the pipeline, not of the ground truth.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from typing import Any, ClassVar

from pydantic import BaseModel, ConfigDict, Field

from tauframe.core.stages import OpenLoopPlatform
from tauframe.core.synthetic import PlaneScene
from tauframe.core.types import Command, Frame
from tauframe.extend.hookspecs import Register, hookimpl


class SyntheticConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    frames: int = Field(90, gt=0)
    width: int = Field(640, ge=32, le=4096)
    height: int = Field(480, ge=32, le=4096)
    hfov_deg: float = Field(70.0, gt=0.0, lt=180.0)
    fps: float = Field(30.0, gt=0.0)
    distance_m: float = Field(12.0, gt=0.0, description="plane distance at t = 0")
    speed: float = Field(1.0, description="forward speed, m/s")
    lateral_speed: float = Field(0.0, description="rightward speed, m/s")
    yaw_rate: float = Field(0.0, description="rad/s, positive turns left")
    noise_std: float = Field(0.0, ge=0.0, description="Gaussian image noise, grey levels")
    seed: int = Field(0, ge=0)


class SyntheticPlatform(OpenLoopPlatform):
    name: ClassVar[str] = "synthetic"
    Config: ClassVar[type[BaseModel]] = SyntheticConfig

    def __init__(self, config: SyntheticConfig) -> None:
        self.config = config
        c = config
        if c.speed > 0 and c.frames / c.fps * c.speed >= c.distance_m:
            from tauframe.errors import ConfigError

            raise ConfigError(
                [
                    f"platform.frames: {c.frames} frames at {c.speed} m/s and {c.fps} Hz reach"
                    f" the plane {c.distance_m} m ahead; use fewer frames or a larger distance_m"
                ]
            )
        self.scene = PlaneScene(
            width=c.width,
            height=c.height,
            hfov_rad=math.radians(c.hfov_deg),
            fps=c.fps,
            z0=c.distance_m,
            v=c.speed,
            v_lateral=c.lateral_speed,
            yaw_rate=c.yaw_rate,
            seed=c.seed,
            noise_std=c.noise_std,
        )
        self.commands = 0
        self.total_frames: int | None = c.frames

    def frames(self) -> Iterator[Frame]:
        return self.scene.frames(self.config.frames)

    def apply(self, command: Command) -> None:
        self.commands += 1

    def facts(self) -> Mapping[str, Any]:
        c = self.config
        return {
            **super().facts(),
            "size": [c.width, c.height],
            "fps": c.fps,
            "scene": "textured plane",
        }

    def metrics(self) -> Mapping[str, Any]:
        return {"commands": self.commands}


@hookimpl
def register_platforms(register: Register) -> None:
    register(SyntheticPlatform)
