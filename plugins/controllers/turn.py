"""Laws for a corridor end: ``turn`` (the reference behaviour) and ``tau_difference``.

``turn`` is tau balancing with its own, larger gains at a reduced speed, which the
reference code switches to when the central tau is small ("turn ahead": kp_e = 1.3,
kp = 1). Balancing turns towards the side with the larger tau, which at a corner is
the side that opens up. Two things differ from plain balancing, both because at a
corner one side often has no features at all:

* a pair with one reading missing counts the missing side as ``open_tau_s`` (no
  features there: no wall close by) instead of skipping the pair;
* when the result is weaker than ``min_u`` (a wall or obstacle straight ahead, both
  sides alike) it still turns at ``min_u``, towards the side whose taus sum larger,
  like the reference code's "obstacle: go left / go right" branch.

``tau_difference`` (experimental) is Kong et al.'s difference maximisation
u = k (tau_2' - tau_1'), with tau' the derivative of a ROI's tau along the heading,
d tau / ds = (d tau / dt) / v, estimated between successive decisions (sense windows)
at least ``min_dt`` apart; 2 is the left ROI and 1 the right one. Heading towards the
left wall, tau_left falls and tau_right grows, so u < 0 turns right: the law damps
the heading against the walls but holds no lateral position of its own.

Sign convention (docs/control.md): u > 0 turns left (counter-clockwise).
"""

from __future__ import annotations

import math
from typing import ClassVar, Literal

from pydantic import BaseModel, ConfigDict, Field

from tauframe.core.supervisor import usable
from tauframe.core.types import Command, ControlState, Readings
from tauframe.extend.hookspecs import Register, hookimpl

from .tau_balancing import Pair, saturate


class TurnConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    v: float = Field(0.25, ge=0.0, description="reduced forward speed while turning, m/s")
    max_u: float = Field(1.0, gt=0.0, description="turn-rate saturation, rad/s")
    pairs: list[Pair] = Field(
        default_factory=lambda: [
            Pair(left="fl", right="fr", k=1.3),
            Pair(left="l", right="r", k=1.0),
        ],
        min_length=1,
    )
    open_tau_s: float = Field(10.0, gt=0.0, description="tau assumed for a side with no reading")
    min_u: float = Field(0.3, ge=0.0, description="weakest turn rate, rad/s")
    prefer: Literal["left", "right"] = Field("left", description="direction on an exact tie")


class Turn:
    name: ClassVar[str] = "turn"
    Config: ClassVar[type[BaseModel]] = TurnConfig
    #: why ``tauframe analyze`` has no corridor model for it
    analysis_skip: ClassVar[str] = "acts at a corridor end, outside the straight-corridor model"

    def __init__(self, config: TurnConfig) -> None:
        self.config = config

    def rois(self) -> set[str]:
        return {n for p in self.config.pairs for n in (p.left, p.right)}

    def command(self, readings: Readings, state: ControlState) -> Command:
        c = self.config
        u, left_sum, right_sum, seen = 0.0, 0.0, 0.0, False
        for pair in c.pairs:
            left, right = usable(readings, pair.left), usable(readings, pair.right)
            if left is None and right is None:
                continue
            seen = True
            left = c.open_tau_s if left is None else left
            right = c.open_tau_s if right is None else right
            u += pair.k * (left - right)
            left_sum, right_sum = left_sum + left, right_sum + right
        if seen and abs(u) < c.min_u:
            if left_sum != right_sum:
                u = math.copysign(c.min_u, left_sum - right_sum)
            else:
                u = c.min_u if c.prefer == "left" else -c.min_u
        return Command(c.v, saturate(u, c.max_u), self.name, state.phase)


class TauDifferenceConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    left: str = Field("fl", description="ROI 2 of u = k (tau_2' - tau_1')")
    right: str = Field("fr", description="ROI 1")
    k: float = Field(1.0, gt=0.0, description="gain, rad/s per (s of tau per m)")
    v: float = Field(0.5, gt=0.0, description="forward speed, m/s (also converts d/dt to d/ds)")
    max_u: float = Field(1.0, gt=0.0, description="turn-rate saturation, rad/s")
    min_dt: float = Field(0.2, gt=0.0, description="shortest time between differenced readings")


class TauDifference:
    """Experimental: see the module docstring."""

    name: ClassVar[str] = "tau_difference"
    Config: ClassVar[type[BaseModel]] = TauDifferenceConfig
    analysis_skip: ClassVar[str] = "depends on the history of readings (a derivative)"

    def __init__(self, config: TauDifferenceConfig) -> None:
        self.config = config
        self._prev: dict[str, tuple[float, float]] = {}
        self._engaged: float | None = None

    def rois(self) -> set[str]:
        return {self.config.left, self.config.right}

    def slope(self, name: str, readings: Readings, t: float) -> float | None:
        """d tau / ds since the remembered reading, remembering this one if far enough."""
        tau = usable(readings, name)
        if tau is None:
            self._prev.pop(name, None)
            return None
        prev = self._prev.get(name)
        if prev is None:
            self._prev[name] = (t, tau)
            return None
        dt = t - prev[0]
        if dt < self.config.min_dt:
            return None
        self._prev[name] = (t, tau)
        return (tau - prev[1]) / (dt * self.config.v)

    def command(self, readings: Readings, state: ControlState) -> Command:
        c = self.config
        if state.phase == "sense":  # a dry run: its u is discarded, the memory kept
            return Command(c.v, 0.0, self.name, state.phase)
        engaged = state.extras.get("selected_at")
        if engaged != self._engaged:
            self._engaged, self._prev = engaged, {}
        s2 = self.slope(c.left, readings, state.t)
        s1 = self.slope(c.right, readings, state.t)
        u = 0.0 if s2 is None or s1 is None else c.k * (s2 - s1)
        return Command(c.v, saturate(u, c.max_u), self.name, state.phase)


@hookimpl
def register_controllers(register: Register) -> None:
    register(Turn)
    register(TauDifference)
