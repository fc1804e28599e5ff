"""The camera's pan (yaw) joint: an actuator with its own dynamics and range.

Why a joint with dynamics and not a pose reset: a stabilised camera only cancels
the body's rotation as well as a real pan unit can follow its command, and a
gaze law that works with an ideal joint can fail with one that saturates, lags
or hits its end stop. So the joint is integrated in sub-steps within each frame
interval: the command (a rate, plus an optional target angle closed by a
position loop) passes an optional first-order lag, then the acceleration and
rate limits, and the angle stops at the range limit (rate zeroed there, as at an
end stop). The angle is about the body's z axis at the lens, so panning turns
the view without moving the lens; positive is left (counter-clockwise from above),
like the body's yaw.

Off by default (``enabled: false``): the camera is then rigidly mounted exactly
as before and every existing config renders the same images.
"""

from __future__ import annotations

import math

from pydantic import BaseModel, ConfigDict, Field


class PanConfig(BaseModel):
    """``platform.camera.pan``: the pan joint (docs/gaze.md)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    enabled: bool = Field(False, description="a pan joint under the camera (off: rigid mount)")
    range_rad: float = Field(
        1.2, gt=0.0, le=math.pi, description="the joint stops at +- this angle (rad)"
    )
    max_rate_rad_s: float = Field(2.0, gt=0.0, description="rate limit (rad/s)")
    max_accel_rad_s2: float = Field(20.0, gt=0.0, description="acceleration limit (rad/s^2)")
    lag_s: float = Field(0.0, ge=0.0, description="first-order lag of the rate command (s)")
    gain: float = Field(
        10.0, ge=0.0, description="position loop (1/s) towards a commanded angle, if any"
    )
    substeps: int = Field(20, ge=1, le=1000, description="integration steps per frame")


class PanJoint:
    """The joint's state and its integration; ``angle`` rad, ``rate`` rad/s."""

    def __init__(self, config: PanConfig) -> None:
        self.config = config
        self.angle = 0.0
        self.rate = 0.0
        self._ref = 0.0  # the lagged rate command
        #: the last command: (rate feed-forward, target angle at the step's end or None)
        self.command: tuple[float, float | None] = (0.0, None)

    def set(self, rate: float, angle: float | None = None) -> None:
        """Command a rate (rad/s) and optionally the angle to be at after the next
        step; non-finite values are refused here so a NaN never reaches the pose."""
        if not math.isfinite(rate) or (angle is not None and not math.isfinite(angle)):
            raise ValueError(f"pan command must be finite, got rate={rate}, angle={angle}")
        self.command = (rate, angle)

    def step(self, dt: float) -> float:
        """Advance ``dt`` seconds; returns the mean rate over the step (what the
        flow between the two frames saw)."""
        c = self.config
        rate_ff, target = self.command
        n = c.substeps
        h = dt / n
        start = self.angle
        for i in range(n):
            want = rate_ff
            if target is not None and c.gain > 0.0:
                # the reference ramps at the feed-forward rate and ends at the target;
                # compared at the sub-step's start, where the angle is measured
                ref_angle = target - rate_ff * (dt - i * h)
                want += c.gain * (ref_angle - self.angle)
            if c.lag_s > 0.0:
                self._ref += (want - self._ref) * min(1.0, h / c.lag_s)
            else:
                self._ref = want
            wanted = max(-c.max_rate_rad_s, min(c.max_rate_rad_s, self._ref))
            dv = max(-c.max_accel_rad_s2 * h, min(c.max_accel_rad_s2 * h, wanted - self.rate))
            self.rate += dv
            self.angle += self.rate * h
            if abs(self.angle) >= c.range_rad:
                self.angle = math.copysign(c.range_rad, self.angle)
                if self.rate * self.angle > 0:
                    self.rate = 0.0  # the end stop
        return (self.angle - start) / dt if dt > 0 else 0.0
