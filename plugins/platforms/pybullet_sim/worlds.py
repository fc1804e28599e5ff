"""World geometry in the floor plane: walls, start, goal line and centre line.

Everything here is plain 2-D geometry with no pybullet in it, so the metrics
(collision, wall distance, centring, goal crossing) are exact and testable without
rendering. A wall is a vertical slab: a centre segment, a thickness and a height.
Corridors are a centre polyline offset by half the width on both sides, with mitred
corners so the faces meet exactly and nothing visible overlaps.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from tauframe.core.types import FloatArray

from .swept import Slabs, Sweep, goal_crossing, slabs, sweep

Point = tuple[float, float]

#: segment lengths (m, along the centre line) of each turning kind when none are given
DEFAULT_SEGMENTS = {"L": [10.0, 8.0], "S": [8.0, 7.0, 8.0]}
DEFAULT_SEGMENTS.update({"U": [8.0, 7.0, 8.0], "Z": [8.0, 7.0, 8.0], "T": [10.0, 8.0]})


class ClutterConfig(BaseModel):
    """Boxes and pillars against the walls' seen faces (generated worlds): seeded by
    the platform seed; each kept ``min_gap_m`` from every other wall and item, so the
    corridor narrows but never closes below that."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    boxes: int = Field(0, ge=0, le=500, description="boxes along the walls")
    pillars: int = Field(0, ge=0, le=500, description="square pillars, floor to wall top")
    box_length_m: tuple[float, float] = Field((0.4, 1.2), description="along the wall")
    box_depth_m: tuple[float, float] = Field((0.3, 0.6), description="into the corridor")
    box_height_m: tuple[float, float] = Field((0.4, 1.2))
    pillar_m: tuple[float, float] = Field((0.25, 0.45), description="pillar side range")
    min_gap_m: float = Field(1.2, gt=0.0, description="free width kept past every item")
    clear_start_m: float = Field(1.5, ge=0.0, description="no item this close to the start")


class WorldConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    kind: Literal["corridor", "L", "S", "U", "Z", "T", "single_wall", "open_box"] = "corridor"
    file: str | None = Field(None, description="YAML world file (walls, start, goal); wins")
    width_m: float = Field(3.85, gt=0.5, description="corridor width between wall faces")
    wall_height_m: float = Field(2.5, gt=0.0)
    wall_thickness_m: float = Field(0.1, gt=0.0)
    length_m: float = Field(20.0, gt=0.0, description="corridor, single wall, open box: to goal")
    segments_m: list[float] | None = Field(
        None, description="centre-line lengths of the straight parts (corner to corner)"
    )
    turn: Literal["left", "right"] = Field(
        "left", description="the first turn's side; T: the branch the goal is in"
    )
    turn_deg: float = Field(90.0, gt=0.0, lt=150.0)
    behind_start_m: float = Field(2.0, ge=0.0, description="walls behind the start")
    beyond_goal_m: float = Field(4.0, ge=0.0, description="walls past the goal line")
    wall_side: Literal["left", "right"] = "left"
    wall_distance_m: float = Field(1.5, gt=0.0, description="single wall: start distance")
    box_m: tuple[float, float] = Field((1.0, 1.0), description="open_box: box size x, y")
    box_at: tuple[float, float] = Field((6.0, 0.5), description="open_box: box centre x, y")
    hall_m: float | None = Field(
        8.0, gt=1.0, description="open_box: width of the hall around the box; null: a bare floor"
    )
    clutter: ClutterConfig = Field(default_factory=ClutterConfig)


@dataclass(frozen=True)
class Wall:
    """A vertical slab on the segment a -> b; ``face`` says which side is seen (+1 left
    of a -> b, -1 right, 0 either), which only the projective texturing needs."""

    a: Point
    b: Point
    thickness: float
    height: float
    face: int = 0
    part: Literal["wall", "box", "pillar"] = "wall"

    @property
    def length(self) -> float:
        return math.dist(self.a, self.b)

    @property
    def yaw(self) -> float:
        return math.atan2(self.b[1] - self.a[1], self.b[0] - self.a[0])

    @property
    def centre(self) -> Point:
        return ((self.a[0] + self.b[0]) / 2, (self.a[1] + self.b[1]) / 2)


@dataclass(frozen=True)
class World:
    kind: str
    walls: tuple[Wall, ...]
    start: tuple[float, float, float]
    goal: tuple[Point, Point]
    centreline: tuple[Point, ...] | None = None
    width: float | None = None

    @cached_property
    def slabs(self) -> Slabs:
        """The walls as slabs in their own frames (vectorised distances)."""
        return slabs([(w.a, w.b, w.thickness) for w in self.walls])

    def wall_distance(self, x: float, y: float) -> float:
        """Distance from a point to the nearest wall surface (0 inside a wall)."""
        if not self.walls:
            return math.inf
        return float(self.slabs.point_distance(np.array([x, y], float)).min())

    def sweep(self, path: Sequence[Point], radius: float) -> Sweep:
        """Clearance and first contact along a swept path (see :mod:`.swept`)."""
        return sweep(self.slabs, path, radius)

    def goal_crossing(self, path: Sequence[Point]) -> float | None:
        """Where along the path it first crosses the goal segment, or None."""
        return goal_crossing(path, *self.goal)

    def crossed_goal(self, p0: Point, p1: Point) -> bool:
        """Whether the move p0 -> p1 crosses the goal segment."""
        return goal_crossing([p0, p1], *self.goal) is not None

    def straight_offset(self, x: float, y: float) -> float | None:
        """Signed lateral offset (left +) from the centre line where the point is on a
        straight part, i.e. at least a corridor width from every corner; else None."""
        if self.centreline is None or len(self.centreline) < 2:
            return None
        pts = np.array(self.centreline)
        margin = self.width if self.width is not None else 0.0
        best: tuple[float, float] | None = None
        for i in range(len(pts) - 1):
            a, b = pts[i], pts[i + 1]
            seg = b - a
            length = float(np.hypot(*seg))
            d = seg / length
            rel = np.array([x, y]) - a
            s = float(rel @ d)
            lat = float(d[0] * rel[1] - d[1] * rel[0])
            lo = margin if i > 0 else -math.inf
            hi = length - margin if i < len(pts) - 2 else math.inf
            if lo <= s <= hi and (best is None or abs(lat) < abs(best[0])):
                best = (lat, s)
        return None if best is None else best[0]

    def facts(self) -> dict[str, Any]:
        def r(v: float) -> float:
            return round(v, 4)

        return {
            "world": self.kind,
            "walls": [[r(w.a[0]), r(w.a[1]), r(w.b[0]), r(w.b[1])] for w in self.walls],
            "wall_thickness_m": self.walls[0].thickness if self.walls else None,
            "start": [r(v) for v in self.start],
            "goal": [[r(v) for v in p] for p in self.goal],
            "centreline": [[r(v) for v in p] for p in self.centreline] if self.centreline else None,
            "width_m": self.width,
        }


# --- construction ----------------------------------------------------------------


def build_world(cfg: WorldConfig, seed: int = 0) -> World:
    """The world of ``cfg``; ``seed`` places its clutter."""
    c = cfg.clutter
    if c.boxes or c.pillars:
        if cfg.file is not None:
            from tauframe.errors import ConfigError

            raise ConfigError(
                [
                    "platform.world.clutter: a world file lists its own walls; clutter is for"
                    " generated worlds (add the boxes to the file's walls)"
                ]
            )
        from .clutter import add_clutter

        return add_clutter(_build(cfg), c, seed)
    return _build(cfg)


def _build(cfg: WorldConfig) -> World:
    if cfg.file is not None:
        from .worldfile import load_world_file

        return load_world_file(Path(cfg.file).expanduser(), cfg)
    if cfg.kind == "single_wall":
        return _single_wall(cfg)
    if cfg.kind == "open_box":
        return _open_box(cfg)
    if cfg.kind == "T":
        return _t_junction(cfg, cfg.segments_m or DEFAULT_SEGMENTS["T"])
    segments = cfg.segments_m or (
        [cfg.length_m] if cfg.kind == "corridor" else DEFAULT_SEGMENTS[cfg.kind]
    )
    n_turns = {"corridor": 0, "L": 1}.get(cfg.kind, 2)
    if len(segments) != n_turns + 1:
        from tauframe.errors import ConfigError

        raise ConfigError(
            [
                f"platform.world.segments_m: a {cfg.kind} corridor has {n_turns + 1} straight"
                f" parts; got {len(segments)} lengths"
            ]
        )
    first = 1.0 if cfg.turn == "left" else -1.0
    signs = {"corridor": [], "L": [first], "S": [first, -first], "U": [first, first]}
    signs["Z"] = [-first, first]
    turns = [s * math.radians(cfg.turn_deg) for s in signs[cfg.kind]]
    return corridor(cfg, segments, turns)


def centre_polyline(segments: list[float], turns: list[float]) -> list[Point]:
    pts: list[Point] = [(0.0, 0.0)]
    heading = 0.0
    for i, length in enumerate(segments):
        x, y = pts[-1]
        pts.append((x + length * math.cos(heading), y + length * math.sin(heading)))
        if i < len(turns):
            heading += turns[i]
    return pts


def corridor(cfg: WorldConfig, segments: list[float], turns: list[float]) -> World:
    centre = centre_polyline(segments, turns)
    # the walls run a little behind the start and past the goal
    ext = np.array(centre, float)
    d0 = unit(ext[1] - ext[0])
    dn = unit(ext[-1] - ext[-2])
    ext[0] -= cfg.behind_start_m * d0
    ext[-1] += cfg.beyond_goal_m * dn
    t = cfg.wall_thickness_m
    walls: list[Wall] = []
    for side in (1.0, -1.0):
        line = _offset(ext, side * (cfg.width_m + t) / 2)
        for i in range(len(line) - 1):
            a, b = line[i].copy(), line[i + 1].copy()
            d = unit(b - a)
            if i > 0:
                a -= d * t / 2
            if i < len(line) - 2:
                b += d * t / 2
            # the inner face of the left wall is on the right of its direction of travel
            walls.append(Wall(as_point(a), as_point(b), t, cfg.wall_height_m, -int(side)))
    end = np.array(centre[-1])
    n = np.array([-dn[1], dn[0]])
    half = cfg.width_m / 2
    goal = (as_point(end + n * half), as_point(end - n * half))
    return World(cfg.kind, tuple(walls), (0.0, 0.0, 0.0), goal, tuple(centre), cfg.width_m)


def _t_junction(cfg: WorldConfig, segments: list[float]) -> World:
    """A stem along +x ending in a cross corridor open both ways; the goal is in the
    branch ``turn``, so the robot must choose it (the supervisor's ``commit.prefer``
    when nothing else tells the two branches apart)."""
    from tauframe.errors import ConfigError

    if len(segments) != 2:
        raise ConfigError(
            [f"platform.world.segments_m: a T has 2 lengths (stem, branch); got {len(segments)}"]
        )
    stem, branch = segments
    w, t, h = cfg.width_m, cfg.wall_thickness_m, cfg.wall_height_m
    near, mid = stem - w / 2, (w + t) / 2  # the branches' near face; slab centre offset
    far = branch + cfg.beyond_goal_m
    walls = (
        Wall((-cfg.behind_start_m, mid), (near - t, mid), t, h, -1),  # stem, left
        Wall((-cfg.behind_start_m, -mid), (near - t, -mid), t, h, 1),  # stem, right
        Wall((stem + mid, -far), (stem + mid, far), t, h, 1),  # across the end
        Wall((near - t / 2, w / 2), (near - t / 2, far), t, h, -1),  # left branch, near side
        Wall((near - t / 2, -w / 2), (near - t / 2, -far), t, h, 1),  # right branch
    )
    s = 1.0 if cfg.turn == "left" else -1.0
    goal = ((stem - w / 2, s * branch), (stem + w / 2, s * branch))
    centre = ((0.0, 0.0), (stem, 0.0), (stem, s * branch))
    return World("T", walls, (0.0, 0.0, 0.0), goal, centre, w)


def _single_wall(cfg: WorldConfig) -> World:
    s = 1.0 if cfg.wall_side == "left" else -1.0
    t = cfg.wall_thickness_m
    y = s * (cfg.wall_distance_m + t / 2)
    end = cfg.length_m + cfg.beyond_goal_m
    wall = Wall((-cfg.behind_start_m, y), (end, y), t, cfg.wall_height_m, -int(s))
    goal = ((cfg.length_m, s * cfg.wall_distance_m), (cfg.length_m, -s * 30.0))
    centre = ((-cfg.behind_start_m, 0.0), (cfg.length_m + cfg.beyond_goal_m, 0.0))
    return World("single_wall", (wall,), (0.0, 0.0, 0.0), goal, centre, None)


def _open_box(cfg: WorldConfig) -> World:
    """A box in the way, in a hall ``hall_m`` wide (behind_start_m behind the start to
    beyond_goal_m past the goal line). The hall is there because a vision-only robot
    needs something to see: on a bare floor (``hall_m: null``) nothing past the box has
    features, and a navigator that never drives into what it has not seen stops there,
    so that world measures the blind fallback's refusal, not obstacle avoidance."""
    (sx, sy), (cx, cy) = cfg.box_m, cfg.box_at
    t = cfg.wall_thickness_m
    hx, hy = (sx - t) / 2, (sy - t) / 2
    corners = [(cx - hx, cy - hy), (cx + hx, cy - hy), (cx + hx, cy + hy), (cx - hx, cy + hy)]
    walls = []
    for i in range(4):
        a, b = np.array(corners[i]), np.array(corners[(i + 1) % 4])
        d = unit(b - a)
        # counter-clockwise around the box: the outside is on the right
        ends = as_point(a - d * t / 2), as_point(b + d * t / 2)
        walls.append(Wall(*ends, t, cfg.wall_height_m, -1))
    if cfg.hall_m is None:
        goal = ((cfg.length_m, -30.0), (cfg.length_m, 30.0))
        return World("open_box", tuple(walls), (0.0, 0.0, 0.0), goal, None, None)
    half = cfg.hall_m / 2
    x0, x1, y = -cfg.behind_start_m, cfg.length_m + cfg.beyond_goal_m, half + t / 2
    if abs(cy) + sy / 2 >= half or cx - sx / 2 <= x0 or cx + sx / 2 >= x1:
        from tauframe.errors import ConfigError

        raise ConfigError(
            [
                f"platform.world.box_at: the box ({sx:g} x {sy:g} m at {cx:g}, {cy:g}) must lie"
                f" inside the hall: |y| < {half:g} m (hall_m / 2), {x0:g} < x < {x1:g} m"
            ]
        )
    # counter-clockwise around the hall (the inside on the left); the long walls span
    # the corners, the end walls fit between their faces, so no two slabs overlap
    for p, q in (
        ((x0 - t, -y), (x1 + t, -y)),
        ((x1 + t / 2, -half), (x1 + t / 2, half)),
        ((x1 + t, y), (x0 - t, y)),
        ((x0 - t / 2, half), (x0 - t / 2, -half)),
    ):
        walls.append(Wall(p, q, t, cfg.wall_height_m, 1))
    goal = ((cfg.length_m, -half), (cfg.length_m, half))
    return World("open_box", tuple(walls), (0.0, 0.0, 0.0), goal, None, None)


def unit(v: FloatArray) -> FloatArray:
    out: FloatArray = v / float(np.hypot(v[0], v[1]))
    return out


def as_point(v: FloatArray) -> Point:
    return (float(v[0]), float(v[1]))


def _offset(line: FloatArray, s: float) -> FloatArray:
    """The polyline moved by ``s`` to its left, with mitred joints."""
    d = np.array([unit(line[i + 1] - line[i]) for i in range(len(line) - 1)])
    n = np.stack([-d[:, 1], d[:, 0]], axis=1)
    out = np.empty_like(line)
    out[0] = line[0] + s * n[0]
    out[-1] = line[-1] + s * n[-1]
    for i in range(1, len(line) - 1):
        out[i] = line[i] + s * (n[i - 1] + n[i]) / (1.0 + float(n[i - 1] @ n[i]))
    return out
