"""A world read from a YAML file (``world.file``): walls, start, goal, centre line.

Why a module of its own: it is the one world that comes from user input, so it is
where every malformed key gets its one-line error naming the file and the key.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tauframe.core.types import FloatArray
from tauframe.errors import DataError

from .worlds import Wall, World, WorldConfig, as_point


def load_world_file(path: Path, cfg: WorldConfig) -> World:
    """A YAML world: ``walls: [[x0, y0, x1, y1], ...]`` (slab centre lines),
    ``start: [x, y, yaw]``, ``goal: [[x0, y0], [x1, y1]]``, optional
    ``centreline: [[x, y], ...]`` and ``width_m``."""
    from tauframe.config.loader import read_yaml
    from tauframe.errors import ConfigError

    try:
        data = read_yaml(path)
    except ConfigError as exc:
        raise DataError(f"platform.world.file: {exc.problems[0]}") from None

    def numbers(key: str, shape: tuple[int, ...]) -> FloatArray:
        want = "x".join("N" if s < 0 else str(s) for s in shape) + " finite numbers"
        want = want if shape else "one finite number"
        try:
            arr = np.array(data[key], dtype=float)
        except KeyError:
            raise DataError(f"{path}: {key}: required key is missing") from None
        except (TypeError, ValueError):
            raise DataError(f"{path}: {key}: expected {want} (rows of one length)") from None
        ok = arr.ndim == len(shape) and all(
            s < 0 or s == n for s, n in zip(shape, arr.shape, strict=True)
        )
        if not ok:
            got = "x".join(str(n) for n in arr.shape) or "one number"
            raise DataError(f"{path}: {key}: expected {want}, got {got}")
        if not np.isfinite(arr).all():
            at = np.argwhere(~np.isfinite(arr))[0]
            where = ".".join(str(int(i)) for i in at)
            bad = arr[tuple(at)]
            raise DataError(f"{path}: {key}.{where}: must be a finite number (got {bad})")
        return arr

    keys = ("walls", "start", "goal", "centreline", "width_m")
    extra = sorted(set(map(str, data)) - set(keys))
    if extra:
        raise DataError(f"{path}: unknown key {extra[0]!r} (expected {', '.join(keys)})")
    segs = numbers("walls", (-1, 4))
    t, h = cfg.wall_thickness_m, cfg.wall_height_m
    walls = tuple(Wall((s[0], s[1]), (s[2], s[3]), t, h) for s in segs)
    for i, w in enumerate(walls):
        if w.length < 1e-6:
            raise DataError(f"{path}: walls.{i}: wall has zero length")
    start = numbers("start", (3,))
    goal = numbers("goal", (2, 2))
    centre = numbers("centreline", (-1, 2)) if "centreline" in data else None
    width = float(numbers("width_m", ())) if "width_m" in data else None
    if width is not None and width <= 0:
        raise DataError(f"{path}: width_m: must be > 0 (got {width:g})")
    return World(
        "file",
        walls,
        (float(start[0]), float(start[1]), float(start[2])),
        (as_point(goal[0]), as_point(goal[1])),
        tuple(as_point(p) for p in centre) if centre is not None else None,
        width,
    )
