"""A scripted motion: turn rates by time, ignoring what the camera sees.

Experiments on perception need a known motion that no feedback changes: the
paper's Fig. 5 drives straight, turns away from a textured patch, then towards it,
and compares the perceived tau with the geometric one. This law reads no ROI and
returns the turn rate the script gives for the current time of the platform clock
(``state.t``; platforms start at 0), so under the supervisor's sense/act it turns
only in act phases, at the script's rate for that moment, and drives straight
while sensing, exactly as a feedback law would be constrained. After the last step
it drives straight (``after: straight``) or stops (``after: stop``).
Sign convention (docs/control.md): u > 0 turns left.
"""

from __future__ import annotations

import itertools
from typing import Any, ClassVar, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from tauframe.core.types import Command, ControlState, Readings
from tauframe.extend.hookspecs import Register, hookimpl


class Step(BaseModel):
    """Turn at ``u`` rad/s until ``until_s`` (platform time) is reached."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    until_s: float = Field(gt=0.0, description="end of this step, s of platform time")
    u: float = Field(0.0, description="turn rate, rad/s (positive: left)")


class ScriptedConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    v: float = Field(0.5, ge=0.0, description="forward speed, m/s")
    max_u: float = Field(1.0, gt=0.0, description="turn-rate saturation, rad/s")
    steps: list[Step] = Field(min_length=1, description="in time order")
    after: Literal["straight", "stop"] = Field("straight", description="after the last step")

    @model_validator(mode="after")
    def _ordered(self) -> ScriptedConfig:
        ends = [s.until_s for s in self.steps]
        if any(b <= a for a, b in itertools.pairwise(ends)):
            raise ValueError(f"steps: until_s must increase (got {ends})")
        return self


class Scripted:
    name: ClassVar[str] = "scripted"
    Config: ClassVar[type[BaseModel]] = ScriptedConfig
    #: why ``tauframe analyze`` has no corridor model for it
    analysis_skip: ClassVar[str] = "open loop: its turn rate depends on time, not on tau"
    #: the smallest valid config, for tauframe.testing (``steps`` has no default)
    example_config: ClassVar[dict[str, Any]] = {"steps": [{"until_s": 1.0, "u": 0.2}]}

    def __init__(self, config: ScriptedConfig) -> None:
        self.config = config

    def rois(self) -> set[str]:
        return set()

    def command(self, readings: Readings, state: ControlState) -> Command:
        c = self.config
        for step in c.steps:
            if state.t < step.until_s:
                u = max(-c.max_u, min(c.max_u, step.u))
                return Command(c.v, u, self.name, state.phase)
        v = c.v if c.after == "straight" else 0.0
        return Command(v, 0.0, self.name, state.phase)


@hookimpl
def register_controllers(register: Register) -> None:
    register(Scripted)
