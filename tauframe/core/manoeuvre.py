"""The supervisor's memory across decisions: measured heading, committed manoeuvres,
blind recovery.

Why committed: a turn classified from one sense window is otherwise undone by the
next one. Slowing down for the turn doubles every tau, and a body that responds
slowly has barely started turning by then, so the next window looks like a corridor
again and the corridor law drives on into the outer wall (issue 12). A manoeuvre is
therefore held, in the direction chosen once, until an exit condition holds.

The heading is what the platform measures (``Frame.motion``: a gyro's yaw rate,
integrated here, or an odometry heading), never ground truth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from tauframe.config.settings import SupervisorConfig
from tauframe.core.classify import History, open_side, usable
from tauframe.core.types import Motion, Readings


def wrap(a: float) -> float:
    """An angle difference in (-pi, pi]."""
    return math.atan2(math.sin(a), math.cos(a))


class HeadingTracker:
    """The measured heading, unwrapped: odometry's heading if the platform gives one,
    else the integral of its yaw rate. ``value`` is None until something is measured.

    The yaw rate at a frame describes the interval that ended at that frame, so it is
    integrated over the time since the previous frame."""

    def __init__(self) -> None:
        self.value: float | None = None
        self._t: float | None = None
        self._odom: float | None = None

    def update(self, t: float, motion: Motion | None) -> None:
        if motion is not None and motion.heading is not None and math.isfinite(motion.heading):
            if self._odom is not None and self.value is not None:
                self.value += wrap(motion.heading - self._odom)
            elif self.value is None:
                self.value = 0.0
            self._odom = motion.heading
        elif motion is not None and motion.yaw_rate is not None and math.isfinite(motion.yaw_rate):
            if self.value is None:
                self.value = 0.0
            elif self._t is not None and t > self._t:
                self.value += motion.yaw_rate * (t - self._t)
        self._t = t


@dataclass(frozen=True)
class Manoeuvre:
    """A committed turn: started at ``t0`` and measured heading ``h0`` (None without a
    measured yaw), turning towards ``direction`` (+1 left, -1 right)."""

    t0: float
    h0: float | None
    direction: float

    def turned(self, heading: float | None) -> float | None:
        """|heading change| since the start, or None without a measured heading."""
        if heading is None or self.h0 is None:
            return None
        return abs(heading - self.h0)


@dataclass(frozen=True)
class Recovery:
    """Blind after readings that were not free: rotate in place towards ``direction``
    from ``t0`` / heading ``h0`` until the rotation is done and features are back."""

    t0: float
    h0: float | None
    direction: float

    def rotated(self, t: float, heading: float | None, rate: float) -> float:
        """The rotation so far: measured where possible, else rate x time."""
        if heading is not None and self.h0 is not None:
            return abs(heading - self.h0)
        return rate * (t - self.t0)


def choose_direction(
    t: float,
    opened: dict[str, float],
    ended: tuple[float, float, float | None] | None,
    readings: Readings,
    hist: History | None,
    config: SupervisorConfig,
) -> float:
    """A new manoeuvre's direction, +1 left or -1 right, in order: the last
    manoeuvre's, if it ended within ``continue_s`` having turned less than
    ``continue_max_rad`` (a corner taken in two goes, not the next corner of an S);
    a side whose wall was seen to end (``opened``: side -> when) within ``memory_s``,
    both within ``tie_s`` of each other a T (``prefer``), else the latest; else
    ``open_side`` of the readings."""
    c = config.commit
    recent = {k: w for k, w in opened.items() if t - w <= c.memory_s}
    if ended is not None and t - ended[0] <= c.continue_s:
        short = c.continue_max_rad is None or ended[2] is None or ended[2] < c.continue_max_rad
        if short:
            return ended[1]  # the last turn, stopped short: carry on the same way
    if len(recent) == 2 and abs(recent["left"] - recent["right"]) <= c.tie_s:
        # both ended: a T, the setting's, unless the taus clearly show more room on
        # one side (an S's next corner, whose two rises came close together)
        score = free_score(readings, config)
        if c.free_margin is not None and abs(score) >= c.free_margin:
            return 1.0 if score > 0 else -1.0
        return 1.0 if c.prefer == "left" else -1.0
    if recent:  # one wall ended (the latest): an L's open side
        return 1.0 if max(recent, key=lambda k: recent[k]) == "left" else -1.0
    return open_side(readings, config.classify, hist, c.prefer)


def free_score(readings: Readings, config: SupervisorConfig) -> float:
    """sum(left - right) / sum(left + right) over the mirrored pairs that both have a
    tau: positive, more room on the left. 0 without such a pair."""
    score = total = 0.0
    for ln, rn in zip(config.classify.left or [], config.classify.right or [], strict=False):
        lv, rv = usable(readings, ln), usable(readings, rn)
        if lv is not None and rv is not None:
            score, total = score + lv - rv, total + lv + rv
    return score / total if total > 0.0 else 0.0
