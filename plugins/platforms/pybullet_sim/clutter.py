"""Clutter along a generated world's walls: boxes and pillars (``world.clutter``).

Why a module of its own: placing items is a seeded search (a draw, a fit test against
every wall, a retry), which has nothing to do with how a world's walls are laid out;
the world builders call :func:`add_clutter` on the world they made.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from tauframe.core.types import FloatArray

from .swept import slabs
from .worlds import ClutterConfig, Wall, World, as_point, unit


def add_clutter(world: World, c: ClutterConfig, seed: int, tries: int = 60) -> World:
    """``world`` with boxes and pillars appended to its walls (``part`` says which):
    each against a seen wall face, at least ``min_gap_m`` from every other wall and
    item and ``clear_start_m`` from the start. An item with no such place after
    ``tries`` draws is left out (a short or narrow world holds fewer)."""
    rng = np.random.default_rng([seed, 31])
    hosts = [w for w in world.walls if w.face != 0]
    if not hosts:
        return world
    lengths = np.array([w.length for w in hosts])
    walls = list(world.walls)
    start = np.array(world.start[:2])
    box: Literal["box", "pillar"] = "box"
    pillar: Literal["box", "pillar"] = "pillar"
    kinds = [box] * c.boxes + [pillar] * c.pillars
    for part in [kinds[int(i)] for i in rng.permutation(len(kinds))]:
        for _ in range(tries):
            host = hosts[int(rng.choice(len(hosts), p=lengths / lengths.sum()))]
            if part == "box":
                size = _draw(rng, c.box_length_m)
                depth = _draw(rng, c.box_depth_m)
                height = min(host.height, _draw(rng, c.box_height_m))
            else:
                size = depth = _draw(rng, c.pillar_m)
                height = host.height
            if host.length < size + 0.2:
                continue
            s0 = float(rng.uniform(0.1, host.length - size - 0.1))
            item = _against(host, s0, size, depth, height, part)
            if _fits(item, host, walls, start, c):
                walls.append(item)
                break
    return World(world.kind, tuple(walls), world.start, world.goal, world.centreline, world.width)


def _draw(rng: np.random.Generator, span: tuple[float, float]) -> float:
    lo, hi = min(span), max(span)
    return float(rng.uniform(lo, hi))


def _against(
    host: Wall, s0: float, size: float, depth: float, height: float, part: Literal["box", "pillar"]
) -> Wall:
    """An item ``size`` long from ``s0`` along ``host``, ``depth`` deep on its seen face."""
    a, b = np.array(host.a), np.array(host.b)
    d = unit(b - a)
    n = np.array([-d[1], d[0]]) * host.face
    off = n * (host.thickness / 2 + depth / 2)
    p0, p1 = a + d * s0 + off, a + d * (s0 + size) + off
    return Wall(as_point(p0), as_point(p1), depth, height, host.face, part)


def _fits(item: Wall, host: Wall, walls: list[Wall], start: FloatArray, c: ClutterConfig) -> bool:
    others = [w for w in walls if w is not host]
    sl = slabs([(item.a, item.b, item.thickness)])
    if float(sl.point_distance(start)[0]) < c.clear_start_m:
        return False
    if not others:
        return True
    other = slabs([(w.a, w.b, w.thickness) for w in others])
    a, b = np.array(item.a), np.array(item.b)
    d = unit(b - a)
    n = np.array([-d[1], d[0]]) * item.thickness / 2
    corners = [a + n, b + n, b - n, a - n]
    gap = min(
        float(other.segment_distance(corners[i], corners[(i + 1) % 4]).min()) for i in range(4)
    )
    return gap >= c.min_gap_m
