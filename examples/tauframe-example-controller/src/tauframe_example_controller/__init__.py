"""Proportional centering: u = k * (tau_l - tau_r) / (tau_l + tau_r).

Tau balancing steers by the difference tau_l - tau_r, which is in seconds: at half
the speed every tau doubles, and so does the turn rate for the same position in
the corridor. Dividing by the sum makes the imbalance dimensionless (-1..1), so one
gain works at any speed. Same sign convention as tauframe: u > 0 turns left; a
robot nearer the left wall has the smaller tau_l and turns right.
"""

from __future__ import annotations

from typing import ClassVar

from pydantic import BaseModel, ConfigDict, Field

from tauframe import Command, ControlState, Readings, Register, hookimpl


class CenteringConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    left: str = Field("l", description="ROI on the left")
    right: str = Field("r", description="ROI on the right")
    k: float = Field(1.0, gt=0.0, description="rad/s per unit of normalised imbalance")
    v: float = Field(0.5, ge=0.0, description="forward speed, m/s")
    max_u: float = Field(1.0, gt=0.0, description="turn-rate saturation, rad/s")


class ProportionalCentering:
    name: ClassVar[str] = "proportional_centering"
    Config: ClassVar[type[BaseModel]] = CenteringConfig

    def __init__(self, config: CenteringConfig) -> None:
        self.config = config

    def rois(self) -> set[str]:
        return {self.config.left, self.config.right}

    def command(self, readings: Readings, state: ControlState) -> Command:
        c = self.config
        left, right = readings.get(c.left), readings.get(c.right)
        if left is None or right is None or left.value is None or right.value is None:
            return Command(c.v, 0.0, self.name, state.phase)  # keep the heading
        imbalance = (left.value - right.value) / (left.value + right.value)
        u = max(-c.max_u, min(c.max_u, c.k * imbalance))
        return Command(c.v, u, self.name, state.phase)


@hookimpl
def register_controllers(register: Register) -> None:
    register(ProportionalCentering)
