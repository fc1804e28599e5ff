"""Single wall: u = +k (tau_x - c) for a wall on the left, -k (tau_x - c) on the right.

With one wall in view there is nothing to balance, so the law holds the wall's tau at
a set point c. Sign convention (docs/control.md): u > 0 turns left. Too close to a
left wall, tau_x < c and u < 0 turns right, away from it; the right wall mirrors it.

``c: auto`` takes c from the first reading after the law is engaged (the averaged
sense window in sense/act mode), as the reference code does on entering its single
wall branch: the robot keeps the distance it had when the other wall disappeared.
The reference then overwrote that value with a constant 1 s; ``c: 1.0`` is that.
``c_min`` / ``c_max`` bound the automatic set point: the first window after a turn or
on a sparse wall can read a distant or noisy point (10-28 s), which the law would
otherwise hold by steering far away from the wall, or at it (issue 12).
Engagement is recognised from ``state.extras["selected_at"]`` (set by the
supervisor), so c is taken afresh each time the law is switched back in. With
``state.extras["sensed_v"]`` (the speed the readings were sensed at, which the
supervisor gives), an automatic c is a distance when the robot slows: a tau sensed
slower than the speed c was taken at is scaled to that speed (faster, it is kept, so
the distance held grows with the speed). A c taken without the speed (none given, or
standing) is compared as read for that engagement. ``c_min_m`` is a floor in metres
(along the ROI's ray, tau x the speed c was sensed at): ``c_min`` alone is a time, so
taken at 0.5 m/s its 1 s held a wall 0.36 m away, 6 cm clear of a 0.3 m robot, and
noise took the rest (single wall left, 0.9 m / 0.3 rad off at it, seed 6106: two
collisions at 5 s).
"""

from __future__ import annotations

import math
from typing import ClassVar, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator

from tauframe.core.supervisor import usable
from tauframe.core.types import Command, ControlState, Readings
from tauframe.core.wallfit import level, wall_bearing
from tauframe.extend.hookspecs import Register, hookimpl

from .tau_balancing import saturate, side_tau


class SingleWallConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    roi: str = Field("fl", description="ROI that sees the wall")
    side: Literal["left", "right"] = Field("left", description="which side the wall is on")
    k: float = Field(1.0, gt=0.0, description="gain, rad/s per s of tau")
    c: float | Literal["auto"] = Field(1.0, description="tau set point in s, or 'auto'")
    c_min: float | None = Field(None, gt=0.0, description="c: auto is at least this, s")
    c_max: float | None = Field(None, gt=0.0, description="c: auto is at most this, s")
    c_min_m: float | None = Field(
        None,
        gt=0.0,
        description="c: auto is at least this many metres along roi's ray (tau x the"
        " speed c is sensed at; c_max still bounds it): a floor on the distance held",
    )
    v: float = Field(0.5, ge=0.0, description="forward speed, m/s")
    max_u: float = Field(1.0, gt=0.0, description="turn-rate saturation, rad/s")
    fallback: str | None = Field(
        None, description="ROI used when ``roi`` has no reading (the same side's inner ROI)"
    )
    align_k: float = Field(
        0.0,
        ge=0.0,
        description="rad/s per rad of the wall's vanishing bearing (its plane fit), added"
        " to u: the law turns parallel to the wall as well as holding its tau; 0: off",
    )
    tau_from: Literal["reading", "plane"] = Field(
        "reading",
        description="'plane': the ROI's tau as it would read parallel to the wall (its"
        " plane fit, where it has one on the law's side), so the set point is a distance"
        " and not part heading; 'reading': the ROI's value as read",
    )
    fallback_ratio: float = Field(
        2.26,
        gt=0.0,
        description="the fallback's tau over roi's for a wall parallel to the heading:"
        " tan of roi's angle over the fallback's (paper5: tan 35.4 / tan 17.5 deg)",
    )

    @field_validator("c")
    @classmethod
    def _positive(cls, value: float | str) -> float | str:
        if isinstance(value, float) and not value > 0.0:
            raise ValueError(f"c must be a tau > 0 s or 'auto' (got {value})")
        return value


class SingleWall:
    name: ClassVar[str] = "single_wall"
    Config: ClassVar[type[BaseModel]] = SingleWallConfig

    def __init__(self, config: SingleWallConfig) -> None:
        self.config = config
        self.sign = 1.0 if config.side == "left" else -1.0
        self.c: float | None = None if config.c == "auto" else float(config.c)
        self._engaged: float | None = None
        self._c_v: float | None = None  # the speed c: auto was sensed at (extras sensed_v)

    def rois(self) -> set[str]:
        extra = {self.config.fallback} if self.config.fallback is not None else set()
        return {self.config.roi} | extra

    def tau(self, readings: Readings) -> float | None:
        """The wall's tau on ``roi``; without a reading there, the fallback's, scaled
        to ``roi``'s angle. Why: the law in navigate.yaml drove on with u = 0 for
        seconds while its outer ROI saw nothing on a sparse wall and the same side's
        inner ROI read (issue 12: into the wall it was yawed at). A far reading there
        (the wall's far part across a yawed view, 10-140 s) turns the robot towards
        that side, which is away from a near, unseen wall on the other."""
        c = self.config
        return side_tau(lambda n: self._level(readings, n), c.roi, c.fallback, c.fallback_ratio)

    def _level(self, readings: Readings, name: str) -> float | None:
        """``name``'s tau; with ``tau_from: plane``, heading-free where its plane fit
        is of the law's wall (``wallfit.level``)."""
        if self.config.tau_from != "plane":
            return usable(readings, name)
        return level(readings, name, self.sign)

    def command(self, readings: Readings, state: ControlState) -> Command:
        tau = self.tau(readings)
        sensed = state.extras.get("sensed_v")
        if self.config.c == "auto" and state.phase != "sense":
            # a sense-phase call is a dry run (its u is discarded): it must not set c
            engaged = state.extras.get("selected_at")
            if engaged != self._engaged:
                self._engaged, self.c, self._c_v = engaged, None, None
            if self.c is None and tau is not None:
                lo, hi = self.config.c_min or 0.0, self.config.c_max or math.inf
                self._c_v = sensed if sensed is not None and sensed > 0.0 else None
                if self.config.c_min_m is not None and self._c_v is not None:
                    lo = max(lo, self.config.c_min_m / self._c_v)
                self.c = min(max(tau, lo), hi)  # a distant or noisy first reading: bounded
        if tau is not None and self._c_v is not None and sensed is not None and sensed > 0.0:
            # tau is distance over speed: a window sensed slower than the set point
            # reads the same distance as a larger tau. Slowed from 0.5 to 0.27 m/s
            # 0.5 m from the wall, the law read "far" and turned into it (U,
            # realistic, 3.0 m, seed 6105: collided at 1.7 s). Faster, the tau is
            # kept: the distance held grows with the speed, never the other way
            tau *= min(sensed / self._c_v, 1.0)
        u = 0.0
        if tau is not None and self.c is not None:
            u = self.sign * self.config.k * (tau - self.c)
        if self.config.align_k > 0.0:
            # the wall's own direction, from whichever ROIs its features fall in: a
            # wall seen only across the image centre (yawed at it) still turns the
            # robot parallel to it, where the tau term had nothing or the wrong side
            bearing = wall_bearing(readings, self.sign)
            if bearing is not None:
                u += self.config.align_k * bearing
        return Command(self.config.v, saturate(u, self.config.max_u), self.name, state.phase)


@hookimpl
def register_controllers(register: Register) -> None:
    register(SingleWall)
