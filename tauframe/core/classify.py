"""Environment classification from ROI readings: the cues and the rules.

Every cue here is computed from what the readings already carry — a tau, a
feature count and the features' plane fit per ROI (:mod:`tauframe.core.wallfit`) —
and, for the cues that need it, the readings of the last decision (one sense
window earlier). None needs features on the wall straight
ahead: the central ROI looks down the corridor, where a sparse texture often gives
it no features at all, so the wall ahead must also be recognised from the side
ROIs (their taus falling together) and from counts. docs/control.md lists each cue
and the order of the rules.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from tauframe.config.settings import Classify
from tauframe.core.types import Readings, RoiReading
from tauframe.core.wallfit import combine as combine_walls
from tauframe.core.wallfit import crossing_time, fitted_side, one_wall, wall_side


def usable(readings: Readings, name: str | None) -> float | None:
    """A ROI's tau if it is a positive finite number; anything else is no reading."""
    if name is None:
        return None
    r = readings.get(name)
    if r is None or r.value is None or not math.isfinite(r.value) or r.value <= 0.0:
        return None
    return float(r.value)


def seen(readings: Readings, names: Sequence[str] | None) -> bool:
    """Whether any of ``names`` (one side's ROIs) has a usable reading."""
    return any(usable(readings, n) is not None for n in names or [])


def inner(cfg: Classify) -> list[str | None]:
    """The inner ROIs: the centre and the nearest ROI of each side, the ones that look
    ahead rather than at the side walls."""
    return [cfg.centre, *(cfg.left or [])[:1], *(cfg.right or [])[:1]]


def count(readings: Readings, name: str | None) -> int:
    r = readings.get(name) if name is not None else None
    return max(r.count, 0) if r is not None else 0


@dataclass(frozen=True)
class History:
    """The last decision's readings, how long ago, and the speed ratio v_then / v_now
    (tau is distance over speed: a tau read at another speed is rescaled by it
    before it is compared, so slowing down for a turn is not a "discontinuity")."""

    previous: Readings
    dt: float
    scale: float = 1.0

    def before(self, name: str) -> float | None:
        v = usable(self.previous, name)
        return None if v is None else v * self.scale


def approach(readings: Readings, cfg: Classify, history: History | None) -> bool:
    """A wall ahead: on both sides (or one side and the centre) a ROI whose tau is
    below ``approach_tau_s`` and fell by at least ``approach_rate`` seconds per second
    since the last decision. Driving straight at a wall, every ROI that sees it reads
    s / v with s shrinking at v, so its tau falls at 1 s per s; in a straight corridor
    a side ROI's tau is stationary (it always looks at the same angle to the wall)."""
    if cfg.approach_rate is None or history is None or history.dt <= 0.0:
        return False

    def falling(names: Sequence[str]) -> bool:
        for name in names:
            now, before = usable(readings, name), history.before(name)
            if now is None or before is None or now >= cfg.ahead_tau_s:
                continue
            if (before - now) / history.dt >= cfg.approach_rate:  # type: ignore[operator]
                return True
        return False

    left, right = falling(cfg.left or []), falling(cfg.right or [])
    centre = falling([cfg.centre] if cfg.centre else [])
    return (left and right) or ((left or right) and centre)


def flat(readings: Readings, cfg: Classify) -> bool:
    """A wall ahead from one sense window: every point of a wall square to the heading
    has the same time-to-transit, so all ROIs that see it read the same tau, while
    along a side wall the inner ROI (a smaller angle) sees farther and reads a larger
    one than the outer (tan 35 / tan 17.5 = 2.2 for the paper ROIs; about 1.5
    measured). Flat: the usable taus of the side and centre ROIs, all below
    ``approach_tau_s``, are within a factor ``flat`` of each other, and there are at
    least three of them or an inner and an outer one of the same side (the pair that
    tells a side wall from a frontal one)."""
    return uniform(readings, cfg, cfg.ahead_tau_s)


def uniform(readings: Readings, cfg: Classify, below: float = math.inf) -> bool:
    """``flat`` without its distance limit (or with ``below`` as the limit)."""
    if cfg.flat is None:
        return False
    names = [*(cfg.left or []), *(cfg.right or []), *([cfg.centre] if cfg.centre else [])]
    taus = [v for n in names if (v := usable(readings, n)) is not None]
    if len(taus) < 2 or max(taus) >= below or max(taus) > cfg.flat * min(taus):
        return False

    def pair(side: Sequence[str]) -> bool:
        return len(side) >= 2 and all(usable(readings, n) is not None for n in (side[0], side[-1]))

    return len(taus) >= 3 or pair(cfg.left or []) or pair(cfg.right or [])


def emptied(readings: Readings, cfg: Classify, history: History | None) -> set[str]:
    """Sides ("left", "right") whose feature count collapsed since the last decision:
    the wall there ended (an opening), or turned away out of view. A side needs at
    least 10 features before, so a sparse wall's flicker is not an opening."""
    if cfg.empty is None or history is None:
        return set()
    out: set[str] = set()
    for side, names in (("left", cfg.left or []), ("right", cfg.right or [])):
        before = sum(count(history.previous, n) for n in names)
        now = sum(count(readings, n) for n in names)
        if before >= 10 and now < cfg.empty * before:
            out.add(side)
    return out


def outer_roi(cfg: Classify, side: str) -> str | None:
    """The outermost ROI of ``side`` ("left" or "right"), None without one: the widest
    angle passes a wall's end first, and cleanly."""
    names = (cfg.left if side == "left" else cfg.right) or []
    return names[-1] if names else None


def rose(readings: Readings, cfg: Classify, history: History | None, fraction: float) -> set[str]:
    """Sides ("left", "right") whose outer ROI's tau rose by at least ``fraction`` since
    the last decision: its wall ended and the ROI now looks through the opening at
    something farther. Remembered, it tells an L's open side long before the corner
    (the outer ROI passes the wall's end first), and a T's two openings apart from an
    L's one."""
    if history is None:
        return set()
    out: set[str] = set()
    for side in ("left", "right"):
        outer = outer_roi(cfg, side)
        if outer is None:
            continue
        now, before = usable(readings, outer), history.before(outer)
        if now is not None and before is not None and now >= (1.0 + fraction) * before:
            out.add(side)
    return out


def jumped(readings: Readings, cfg: Classify, history: History | None) -> bool:
    """A side ROI's tau changed by at least ``jump`` (relative) since the last decision."""
    if cfg.jump is None or history is None:
        return False
    for name in (cfg.left or []) + (cfg.right or []):
        now, before = usable(readings, name), history.before(name)
        if now is not None and before is not None and abs(now / before - 1.0) >= cfg.jump:
            return True
    return False


def classify(
    readings: Readings,
    cfg: Classify,
    previous: Readings | None = None,
    was: str | None = None,
    history: History | None = None,
) -> str:
    """The environment class of one set of readings (docs/control.md).

    ``history`` (or just ``previous``, the readings of the last decision, taken as
    0.65 s ago at the same speed) feeds the cues that compare two decisions; ``was``
    (the last decision's class) the hysteresis that keeps a turn going once the
    robot has slowed down for it: tau grows as speed drops, so the entry threshold
    alone would end the turn as soon as the turning law's lower speed took effect.
    """
    if history is None and previous is not None:
        history = History(previous, 0.65)
    left = [usable(readings, n) for n in cfg.left or []]
    right = [usable(readings, n) for n in cfg.right or []]
    has_left = any(v is not None for v in left)
    has_right = any(v is not None for v in right)
    centre = usable(readings, cfg.centre)
    total = sum(max(r.count, 0) for r in readings.values())
    if total < cfg.min_features:
        return "blind"
    limit = cfg.exit_tau_s if was == "turn" else cfg.turn_tau_s
    if centre is not None and centre < limit:
        return "turn"
    if cfg.fit_ahead and (ahead := crossing_time(readings)) is not None and ahead < limit:
        return "turn"  # a wall across the way, fitted in the side ROIs: as the centre's
    if approach(readings, cfg, history) or flat(readings, cfg):
        return "turn"
    if not has_left and not has_right:
        # only the centre reads: a wall its plane fit can follow is still a wall
        side = wall_side(readings, [cfg.centre] if cfg.centre else [])
        if side is None:
            return "blind"
        return "wall_left" if side > 0 else "wall_right"
    if cfg.imbalance is not None:
        for lv, rv in zip(left, right, strict=False):  # extra ROIs on one side: unpaired
            if lv is not None and rv is not None and abs(lv - rv) / (lv + rv) >= cfg.imbalance:
                return "turn"
    if jumped(readings, cfg, history) or emptied(readings, cfg, history):
        return "turn"
    if has_left and has_right:
        across = one_wall(readings, cfg)
        if across is None:
            return "corridor"
        return "wall_left" if across > 0 else "wall_right"
    # the wall's side by its plane fit, not by the ROIs it falls in: yawed at a wall,
    # its far part shows across the image centre (tauframe.core.wallfit)
    side = fitted_side(
        readings, 1.0 if has_left else -1.0, (cfg.left if has_left else cfg.right) or []
    )
    if side is not None:
        return "wall_left" if side > 0 else "wall_right"
    return "wall_left" if has_left else "wall_right"


def free_distance(readings: Readings, cfg: Classify, speed: float, ahead: bool = False) -> float:
    """How far ahead the readings showed free space, in metres: tau is the time until a
    seen point crosses the plane through the robot square to its heading, so tau x
    speed is its distance along the heading; the nearest one bounds a blind creep.
    Zero when the centre was within the turn threshold; infinite with no reading.
    ``ahead``: zero unless an inner ROI read — an outer ROI's point 2.7 m along the
    heading is on the side wall, and says nothing of a featureless wall ahead (a
    135 degree corner's, crept into at 0.3 m/s on the strength of one)."""
    centre = usable(readings, cfg.centre)
    if centre is not None and centre < cfg.turn_tau_s:
        return 0.0
    if ahead and all(usable(readings, n) is None for n in inner(cfg)):
        return 0.0
    taus = [v for n in readings if (v := usable(readings, n)) is not None]
    return min(taus) * speed if taus else math.inf


def _mean(values: Sequence[float]) -> float:
    return sum(values) / len(values)


def average_readings(
    window: Sequence[Readings],
    statistic: str = "mean",
    min_fraction: float = 0.0,
    counts: str = "mean",
) -> dict[str, RoiReading]:
    """Per ROI: the mean (median, or min: the nearest) of the usable values over the window, None if
    fewer than ``min_fraction`` of the window's frames had one (a value seen in one
    frame of six is, on a sparse view, mostly a few noisy tracks near the focus of
    expansion), and the mean (or median, ``counts``) feature count."""
    names: dict[str, None] = {}
    for readings in window:
        names.update(dict.fromkeys(readings))
    combine: Callable[[list[float]], float] = _mean
    if statistic == "median":
        combine = statistics.median
    elif statistic == "min":
        combine = min
    count_of = statistics.median if counts == "median" else _mean
    out: dict[str, RoiReading] = {}
    for name in names:
        values = [v for r in window if (v := usable(r, name)) is not None]
        n = [r[name].count for r in window if name in r]
        ok = values and len(values) >= min_fraction * len(window)
        value = float(combine(values)) if ok else None
        fits = [f for r in window if name in r and (f := r[name].wall) is not None]
        wall = combine_walls(fits) if value is not None else None
        out[name] = RoiReading(name, value, round(count_of(n)) if n else 0, wall)
    return out
