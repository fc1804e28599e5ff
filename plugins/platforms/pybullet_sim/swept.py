"""Collision and goal crossing along the path a robot swept between two frames.

Why not the end pose alone: at 1 frame/s, or at a speed the corridor was not made
for, one frame interval carries the robot further than a wall is thick, and an
end-pose test lets it pass through the wall and "reach" the goal behind it. The
path between frames is known: the unicycle's exact arc (as a chord polyline within
:data:`ARC_TOLERANCE_M` of it) and the skid-steer's pose after each physics step.
Each straight piece is tested against every wall slab, exactly: the distance from
a segment to a rectangle, with the robot's radius. Plain 2-D geometry, no pybullet,
so it is testable without rendering.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from tauframe.core.types import BoolArray, FloatArray

Point = tuple[float, float]

#: the largest gap between the unicycle's arc and the chords that stand for it
ARC_TOLERANCE_M = 1e-3
#: no step is cut into more chords than this (a pathological u at a huge v)
MAX_CHORDS = 2000


@dataclass(frozen=True)
class Slabs:
    """Wall slabs in their own frames: origin ``a``, unit direction ``d``, length,
    half thickness (one row per wall)."""

    a: FloatArray
    d: FloatArray
    length: FloatArray
    half: FloatArray

    def local(self, p: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(along, across) of point ``p`` in every wall's frame."""
        rel = p - self.a
        along = rel[:, 0] * self.d[:, 0] + rel[:, 1] * self.d[:, 1]
        across = rel[:, 1] * self.d[:, 0] - rel[:, 0] * self.d[:, 1]
        return along, across

    def point_distance(self, p: FloatArray) -> FloatArray:
        """Distance from ``p`` to each slab (0 inside)."""
        u, v = self.local(p)
        du = np.maximum(0.0, np.maximum(-u, u - self.length))
        dv = np.maximum(0.0, np.abs(v) - self.half)
        out: FloatArray = np.hypot(du, dv)
        return out

    def segment_distance(self, p0: FloatArray, p1: FloatArray) -> FloatArray:
        """Exact distance from the segment p0 -> p1 to each slab: 0 where they meet,
        else the least of the endpoints' distances to the slab and the slab's
        corners' distances to the segment (both shapes are convex)."""
        u0, v0 = self.local(p0)
        u1, v1 = self.local(p1)
        hit = _clips(u0, v0, u1 - u0, v1 - v0, self.length, self.half)
        best = np.minimum(self.point_distance(p0), self.point_distance(p1))
        seg = p1 - p0
        n2 = float(seg @ seg)
        for su, sv in ((0.0, -1.0), (0.0, 1.0), (1.0, -1.0), (1.0, 1.0)):
            corner = self.a + self.d * (su * self.length)[:, None]
            corner += np.stack([-self.d[:, 1], self.d[:, 0]], axis=1) * (sv * self.half)[:, None]
            rel = corner - p0
            s = np.clip((rel @ seg) / n2, 0.0, 1.0) if n2 > 0 else np.zeros(len(rel))
            closest = p0 + s[:, None] * seg
            best = np.minimum(best, np.hypot(*(corner - closest).T))
        out: FloatArray = np.where(hit, 0.0, best)
        return out


def slabs(walls: Sequence[tuple[Point, Point, float]]) -> Slabs:
    """Slabs from (a, b, thickness) per wall."""
    a = np.array([w[0] for w in walls], float).reshape(-1, 2)
    b = np.array([w[1] for w in walls], float).reshape(-1, 2)
    length = np.linalg.norm(b - a, axis=1)
    d = (b - a) / np.maximum(length, 1e-12)[:, None]
    half = np.array([w[2] / 2 for w in walls], float)
    return Slabs(a, d, length, half)


def _clips(
    u0: FloatArray, v0: FloatArray, du: FloatArray, dv: FloatArray, L: FloatArray, h: FloatArray
) -> BoolArray:
    """Whether each segment meets its rectangle [0, L] x [-h, h] (Liang-Barsky)."""
    lo = np.zeros_like(u0)
    hi = np.ones_like(u0)
    ok = np.ones(u0.shape, bool)
    for p, q in ((-du, u0), (du, L - u0), (-dv, v0 + h), (dv, h - v0)):
        parallel = p == 0
        ok &= ~(parallel & (q < 0))
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(parallel, 0.0, q / np.where(parallel, 1.0, p))
        lo = np.where(~parallel & (p < 0), np.maximum(lo, t), lo)
        hi = np.where(~parallel & (p > 0), np.minimum(hi, t), hi)
    out: BoolArray = ok & (lo <= hi)
    return out


@dataclass(frozen=True)
class Sweep:
    """What a swept path did: the least clearance to any wall, and where along the
    path (segment index + fraction) it first came within the radius, or None."""

    clearance: float
    contact: float | None


def sweep(walls: Slabs, path: Sequence[Point], radius: float) -> Sweep:
    """The path's clearance and first contact (closer to a wall than ``radius``)."""
    pts = np.array(path, float).reshape(-1, 2)
    if len(walls.a) == 0:
        return Sweep(math.inf, None)
    if len(pts) == 1:
        pts = np.vstack([pts, pts])
    clearance = math.inf
    contact: float | None = None
    for i in range(len(pts) - 1):
        dist = walls.segment_distance(pts[i], pts[i + 1])
        clearance = min(clearance, float(dist.min()))
        if contact is None and (dist < radius).any():
            firsts = [
                _first_within(walls, int(w), pts[i], pts[i + 1], radius)
                for w in np.nonzero(dist < radius)[0]
            ]
            contact = i + min(firsts)
    return Sweep(clearance, contact)


def _first_within(walls: Slabs, w: int, p0: FloatArray, p1: FloatArray, radius: float) -> float:
    """The least s in [0, 1] with p0 + s (p1 - p0) within ``radius`` of wall ``w``.
    The distance to a convex slab is convex along a segment: a golden-section search
    finds its minimum, then bisection the first crossing before it."""

    def f(s: float) -> float:
        return float(walls.point_distance(p0 + s * (p1 - p0))[w]) - radius

    if f(0.0) < 0:
        return 0.0
    lo, hi = 0.0, 1.0
    g = (math.sqrt(5) - 1) / 2
    for _ in range(60):
        m1, m2 = hi - g * (hi - lo), lo + g * (hi - lo)
        if f(m1) <= f(m2):
            hi = m2
        else:
            lo = m1
    lo, hi = 0.0, (lo + hi) / 2  # f(lo) >= 0 > f(hi)
    for _ in range(60):
        mid = (lo + hi) / 2
        lo, hi = (lo, mid) if f(mid) < 0 else (mid, hi)
    return hi


def goal_crossing(path: Sequence[Point], q0: Point, q1: Point) -> float | None:
    """Where along the path (segment index + fraction) it first crosses the goal
    segment q0 -> q1 (ending on it counts), or None."""
    for i in range(len(path) - 1):
        p0, p1 = path[i], path[i + 1]
        d1, d2 = _orient(q0, q1, p0), _orient(q0, q1, p1)
        d3, d4 = _orient(p0, p1, q0), _orient(p0, p1, q1)
        if d1 * d2 <= 0 and d3 * d4 <= 0 and d1 != d2:
            return i + d1 / (d1 - d2)
    return None


def _orient(a: Point, b: Point, c: Point) -> float:
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def arc_chords(v: float, u: float, dt: float) -> int:
    """How many chords keep the arc of (v, u) over dt within ARC_TOLERANCE_M."""
    turn = abs(u) * dt
    if turn < 1e-9 or v == 0:
        return 1
    r = abs(v / u)
    if r <= ARC_TOLERANCE_M:
        return 1
    per_chord = 2.0 * math.acos(1.0 - ARC_TOLERANCE_M / r)
    return max(1, min(MAX_CHORDS, math.ceil(turn / per_chord)))
