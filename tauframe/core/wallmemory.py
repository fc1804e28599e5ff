"""Walls remembered in odometry: what the plane fits showed the robot heading into.

Why: a blind creep is bounded by how far the last readings showed free space (the
nearest tau x speed), but a wall met at a slant shows its features only where they
happen to be. Yawed 0.2-0.3 rad at a wall 0.5-0.6 m away, its far part read 9-300 s
in one inner ROI while the part straight ahead showed nothing, and the creep drove on
into it at 0.3 m/s (single wall left, realistic, seed 4000: 2 of that world's 4
distinct failures; the wall gate, tauframe/core/wallgate.py, has the other 2). The
ROI's plane fit had said where the wall was (:class:`tauframe.core.types.WallFit`: a
line in the robot's frame, given the speed it was sensed at) one decision earlier,
and the next decision's readings, with no fit, replaced it. Kept in odometry for
``keep_s``, the line bounds the creep from wherever the robot is by then.

Only walls the robot was heading into are kept (vanishing at least ``MIN_BEARING``
from the heading), fitted on at least ``MIN_FEATURES`` features, the newest per ROI,
and only while the heading stays within ``MAX_TURN_RAD`` of the one they were seen
from: kept as an infinite line, a side wall would cross the next leg's way after a
corner.

Off by default and in configs/navigate.yaml: measured over every world kind (seeds
6106 and 6107) it lost 3 runs and gained none, each where a creep it forbade would
have let the laws take over again (docs/control.md, "Blind fallback").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from tauframe.core.types import Readings

#: a fitted wall vanishing at least this far from the heading is one the robot is
#: heading into (yawed at it, or across the way); nearer the heading it runs along
MIN_BEARING = 0.2
#: the fewest features a kept fit has (twice a fit's minimum: one small fit is noise)
MIN_FEATURES = 10
#: a line is dropped once the heading has turned this far from the one it was seen from
MAX_TURN_RAD = 0.5
#: a wall the heading closes on more slowly than this (sine of the angle) is run along
MIN_CLOSING = math.sin(0.05)


@dataclass(frozen=True)
class Line:
    """A wall's line in the odometry frame: points p with n . p = d, n the unit
    normal towards the wall from where it was seen."""

    nx: float
    ny: float
    d: float
    #: when it was seen, and the heading it was seen from
    t: float
    heading: float


class WallMemory:
    """The pose integrated from the measured heading and the commanded speed, and the
    lines of the fits seen from it within ``keep_s``. The pose is the body's: with a
    camera on a pan joint the fits are in the camera's frame, so the supervisor
    keeps no memory then."""

    def __init__(self, margin_m: float, keep_s: float) -> None:
        self.margin_m, self.keep_s = margin_m, keep_s
        self.x = self.y = 0.0
        self.heading: float | None = None
        self.lines: dict[str, Line] = {}  # the newest per ROI

    def move(self, heading: float | None, v: float, dt: float) -> None:
        """Advance the pose by ``v`` over ``dt`` at ``heading``. Without a measured
        heading nothing can be placed: the memory is emptied."""
        if heading is None or not math.isfinite(heading):
            self.heading, self.lines = None, {}
            return
        if self.heading is not None and dt > 0.0 and math.isfinite(v):
            mid = 0.5 * (self.heading + heading)
            self.x += v * dt * math.cos(mid)
            self.y += v * dt * math.sin(mid)
        self.heading = heading

    def observe(self, t: float, readings: Readings, speed: float) -> None:
        """Keep the lines of this decision's fits that the robot heads into (sensed at
        ``speed``); forget those older than ``keep_s``."""
        self.lines = {k: ln for k, ln in self.lines.items() if self._kept(ln, t)}
        h = self.heading
        if h is None or not (math.isfinite(speed) and speed > 0.0):
            return
        for name, r in readings.items():
            fit = r.wall
            if fit is None or r.value is None or r.count < MIN_FEATURES:
                continue
            if fit.a <= 0.0 or abs(fit.bearing) < MIN_BEARING:
                continue
            p, q = fit.a / speed, -fit.b / speed  # p X + q Y = 1, X ahead, Y left
            norm = math.hypot(p, q)
            if not (math.isfinite(norm) and norm > 0.0):
                continue
            cx, cy = p / norm, q / norm  # unit normal, robot frame
            nx = cx * math.cos(h) - cy * math.sin(h)
            ny = cx * math.sin(h) + cy * math.cos(h)
            self.lines[name] = Line(nx, ny, nx * self.x + ny * self.y + 1.0 / norm, t, h)

    def _kept(self, line: Line, t: float) -> bool:
        h = self.heading
        return t - line.t <= self.keep_s and h is not None and abs(h - line.heading) <= MAX_TURN_RAD

    def room(self, t: float) -> float:
        """How far the robot can drive straight on before it comes within
        ``margin_m`` of a kept wall (0 when it already is, infinite with none ahead)."""
        h = self.heading
        if h is None:
            return math.inf
        ex, ey = math.cos(h), math.sin(h)
        best = math.inf
        for ln in self.lines.values():
            if not self._kept(ln, t):
                continue
            gap = ln.d - (ln.nx * self.x + ln.ny * self.y)  # perpendicular, towards it
            closing = ln.nx * ex + ln.ny * ey
            if gap <= 0.0 or closing < MIN_CLOSING:
                continue  # passed it, or running along it or away from it
            best = min(best, max(0.0, (gap - self.margin_m) / closing))
        return best
