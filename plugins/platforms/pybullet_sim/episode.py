"""Episode bookkeeping: outcome, path, centring, wall clearance, frame rate.

Kept apart from the platform so the metrics are plain arithmetic over poses, and
each one's definition sits in one place (docs/simulation.md repeats them).
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from .worlds import World


@dataclass
class Episode:
    world: World
    radius: float
    outcome: str | None = None  # "goal", "collision", "timeout"
    sim_time: float = 0.0
    path_length: float = 0.0
    min_wall_distance: float = math.inf
    frames: int = 0
    render_s: list[float] = field(default_factory=list)
    _offsets: list[float] = field(default_factory=list)
    _wall_start: float | None = None
    _wall_end: float | None = None

    def start(self, x: float, y: float) -> None:
        self._wall_start = time.perf_counter()
        self._observe(x, y)

    def frame(self, render_s: float) -> None:
        self.frames += 1
        self.render_s.append(render_s)

    def finish(self) -> None:
        """The end of the closed loop: the last frame has been processed too."""
        if self._wall_start is not None and self._wall_end is None:
            self._wall_end = time.perf_counter()

    def move(
        self,
        p0: tuple[float, float],
        p1: tuple[float, float],
        t: float,
        path: Sequence[tuple[float, float]] = (),
    ) -> str | None:
        """Account for a step p0 -> p1 ending at sim time t; returns the outcome if the
        episode ended. ``path`` is the swept path between them (the unicycle's arc as
        chords, the skid-steer's physics steps); without it, the straight segment.
        The robot collided if any point of the path came within its radius of a wall
        (not only the end pose: a fast step can cross a wall), and reached the goal
        if the path crossed the goal line before any such contact."""
        pts = [p0, *path] if path else [p0, p1]
        if pts[-1] != p1:
            pts.append(p1)
        self.sim_time = t
        self.path_length += sum(math.dist(a, b) for a, b in itertools.pairwise(pts))
        self._observe(*p1)
        swept = self.world.sweep(pts, self.radius)
        self.min_wall_distance = min(self.min_wall_distance, swept.clearance)
        goal = self.world.goal_crossing(pts)
        if swept.contact is not None and (goal is None or swept.contact <= goal):
            self.outcome = "collision"
        elif goal is not None:
            self.outcome = "goal"
        return self.outcome

    def _observe(self, x: float, y: float) -> float:
        d = self.world.wall_distance(x, y)
        self.min_wall_distance = min(self.min_wall_distance, d)
        offset = self.world.straight_offset(x, y)
        if offset is not None:
            self._offsets.append(offset)
        return d

    def metrics(self) -> dict[str, Any]:
        wall = None
        if self._wall_start is not None and self._wall_end is not None:
            wall = self._wall_end - self._wall_start
        n = len(self._offsets)
        rms = math.sqrt(sum(o * o for o in self._offsets) / n) if n else None
        render = sorted(self.render_s)
        return {
            "success": self.outcome == "goal",
            "collided": self.outcome == "collision",
            "outcome": self.outcome or "stopped",
            "sim_time_s": round(self.sim_time, 4),
            "path_length_m": round(self.path_length, 4),
            "mean_speed_mps": round(self.path_length / self.sim_time, 4) if self.sim_time else 0.0,
            "centering_rms_m": round(rms, 4) if rms is not None else None,
            "centering_samples": len(self._offsets),
            "min_wall_distance_m": (
                round(self.min_wall_distance, 4) if math.isfinite(self.min_wall_distance) else None
            ),
            "sim_fps": round(self.frames / wall, 2) if wall else None,
            "render_ms_median": round(1e3 * render[len(render) // 2], 3) if render else None,
        }
