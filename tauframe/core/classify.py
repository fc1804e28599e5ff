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
from collections.abc import Sequence
from dataclasses import dataclass

from tauframe.config.settings import Classify
from tauframe.core.types import Readings, RoiReading
from tauframe.core.wallfit import combine as combine_walls
from tauframe.core.wallfit import fitted_side, one_wall, wall_side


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


def rose(readings: Readings, cfg: Classify, history: History | None, fraction: float) -> set[str]:
    """Sides ("left", "right") whose outer ROI's tau rose by at least ``fraction`` since
    the last decision: its wall ended and the ROI now looks through the opening at
    something farther. Remembered, it tells an L's open side long before the corner
    (the outer ROI passes the wall's end first), and a T's two openings apart from an
    L's one."""
    if history is None:
        return set()
    out: set[str] = set()
    for side, names in (("left", cfg.left or []), ("right", cfg.right or [])):
        if not names:
            continue
        outer = names[-1]  # the widest angle passes a wall's end first, and cleanly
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


def one_outer_empty(readings: Readings, pairs: list[tuple[str, str]]) -> float | None:
    """+1 / -1 when the inner mirrored pairs all read and of the outermost pair only
    the other side does: that side's wall has ended within view. Weak evidence (a
    sparse wall leaves a ROI empty), but better than the taus' last tie-break: at an
    S's second corner, the inner pair 0.2 % apart chose left with ``fr`` empty for 3 s
    (skid-steer, bernoulli, seed 6104: the robot turned 270 degrees and ran out of
    time)."""
    if len(pairs) < 2:
        return None
    if any(usable(readings, a) is None or usable(readings, b) is None for a, b in pairs[:-1]):
        return None
    lo, ro = (usable(readings, n) for n in pairs[-1])
    if (lo is None) == (ro is None):
        return None
    return 1.0 if lo is None else -1.0


def open_side(
    readings: Readings, cfg: Classify, history: History | None, prefer: str = "left"
) -> float:
    """Which way to turn, +1 left or -1 right, chosen once per manoeuvre.

    In order: the outermost mirrored pair that both have a reading, if they differ by
    ``OUTER_MARGIN`` of their sum; the mirrored pairs together (turn towards the larger
    taus: the side that is farther away); a side that emptied since the last decision
    (its wall ended); a side with no reading while the other has one (nothing close
    there); a side whose nearest reading is ``NEARER`` times nearer than the other's
    (its wall is there); an outer ROI empty with every inner pair reading
    (``one_outer_empty``); ``prefer``. A missing reading alone is weak evidence of an
    opening — on a sparse wall a ROI is often empty next to a wall — so it comes after
    the taus.

    Why the outer pair first: at a corner the inner ROIs look at the wall ahead, which
    every ROI sees alike, and a heading yawed by a few degrees makes the side it is
    yawed towards read a few per cent farther — the pair sum then follows the yaw, not
    the opening (issue 12: U and L corners turned the wrong way on a 3 % difference of
    the inner pair). The outer ROIs see the closed side's wall and, on the open side,
    through the opening: 1.4 x apart at the turn threshold in a 3.85 m L.
    """
    sharp = sharp_corner(readings, cfg)
    if sharp is not None:
        return sharp
    pairs = list(zip(cfg.left or [], cfg.right or [], strict=False))
    for ln, rn in reversed(pairs):  # the outermost pair that both read
        lv, rv = usable(readings, ln), usable(readings, rn)
        if lv is not None and rv is not None:
            if abs(lv - rv) >= OUTER_MARGIN * (lv + rv):
                return 1.0 if lv > rv else -1.0
            break
    score, total = pair_sums(readings, cfg)
    if total > 0.0 and abs(score) >= 0.02 * total:
        return 1.0 if score > 0 else -1.0
    gone = emptied(readings, cfg, history) if cfg.empty is not None else set()
    if len(gone) == 1:
        return 1.0 if "left" in gone else -1.0
    has_left, has_right = seen(readings, cfg.left), seen(readings, cfg.right)
    if has_left != has_right:
        wall = fitted_side(readings, 1.0 if has_left else -1.0)
        if wall is not None:
            return -wall  # away from the seen wall, on its side by its plane fit
        names = (cfg.left if has_left else cfg.right) or []
        taus = [v for n in names if (v := usable(readings, n)) is not None]
        centre = usable(readings, cfg.centre)
        if centre is not None and taus and min(taus) >= SEEN_FARTHER * centre:
            # the seen side reads farther than what is ahead: the heading points at a
            # near surface that recedes towards that side (a robot yawed at a wall whose
            # texture shows nothing); along a corridor or into an L the sides always read
            # nearer than the centre, so the empty side is the opening only then
            return 1.0 if has_left else -1.0
        return -1.0 if has_left else 1.0
    if has_left and has_right:  # both read, but not in a mirrored pair
        near_l = min(v for n in cfg.left or [] if (v := usable(readings, n)) is not None)
        near_r = min(v for n in cfg.right or [] if (v := usable(readings, n)) is not None)
        if max(near_l, near_r) >= NEARER * min(near_l, near_r):
            return 1.0 if near_l > near_r else -1.0
        side = one_outer_empty(readings, pairs)
        if side is not None:
            return side
    if total > 0.0 and score != 0.0:
        return 1.0 if score > 0 else -1.0
    return 1.0 if prefer == "left" else -1.0


def sharp_corner(readings: Readings, cfg: Classify) -> float | None:
    """+1 (left) or -1 (right) when the readings show a corner sharper than 90 degrees,
    turning towards the side that reads nearer; None otherwise.

    Why: past 90 degrees the corner's outer wall comes back towards the robot on the
    open side, so that side reads *nearer*, and the rules that turn towards the larger
    taus turn the wrong way. Measured on issue 12's 135 degree corners, "towards the
    larger taus" was wrong in 41 of 44 decisions (right in 396 of 463 at 90 degrees).
    The signature (all from one window, every ROI needed): the wall ahead slopes
    steadily from one side to the other (inner ROIs ``SHARP_SLOPE`` x apart, the centre
    between them), and both outer ROIs see near surfaces — no opening in view at
    either side (the far side's outer at most ``SHARP_OUTER`` x the near side's: at a
    90 degree corner the open side's outer ROI looks through the opening, 2.4-4 x) —
    with the far inner ROI at most ``SHARP_AHEAD`` x the centre (a 45 degree corner's
    inner ROI looks down the new leg: 1.6 x)."""
    left, right = cfg.left or [], cfg.right or []
    if len(left) < 2 or len(right) < 2:
        return None  # one ROI a side: no inner/outer shape to read
    v = [usable(readings, n) for n in (left[-1], left[0], cfg.centre, right[0], right[-1])]
    if any(x is None for x in v):
        return None
    left_o, left_i, c, right_i, right_o = (float(x) for x in v)  # type: ignore[arg-type]
    left_near = left_i < right_i
    near_far = ((left_o, left_i), (right_o, right_i))
    (no, ni), (fo, fi) = near_far if left_near else near_far[::-1]
    shape = no < ni and fo < fi and ni < c < fi * 1.05
    if not shape or fi < SHARP_SLOPE * ni or fo > SHARP_OUTER * no or fi > SHARP_AHEAD * c:
        return None
    return 1.0 if left_near else -1.0


def pair_sums(readings: Readings, cfg: Classify) -> tuple[float, float]:
    """sum(left - right) and sum(left + right) over the mirrored pairs that both have a
    tau: the first positive, more room on the left."""
    score = total = 0.0
    for ln, rn in zip(cfg.left or [], cfg.right or [], strict=False):
        lv, rv = usable(readings, ln), usable(readings, rn)
        if lv is not None and rv is not None:
            score, total = score + lv - rv, total + lv + rv
    return score, total


#: sharp_corner: the far inner ROI at least this many times the near one (a sloping wall)
SHARP_SLOPE = 1.3
#: sharp_corner: the far outer ROI at most this many times the near one (no opening seen)
SHARP_OUTER = 2.0
#: sharp_corner: the far inner ROI at most this many times the centre
SHARP_AHEAD = 1.5
#: open_side: the seen side reads at least this many times the centre's tau
SEEN_FARTHER = 1.5
#: open_side: the outermost pair decides when it differs by this fraction of its sum
#: (1.1 x); a frontal wall seen by both outer ROIs reads this far apart at about 4 degrees of yaw
OUTER_MARGIN = 0.05
#: open_side: without a mirrored pair, one side's nearest reading this many times the
#: other's is the closed side
NEARER = 1.5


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
    """Per ROI: the mean (or median) of the usable values over the window, None if
    fewer than ``min_fraction`` of the window's frames had one (a value seen in one
    frame of six is, on a sparse view, mostly a few noisy tracks near the focus of
    expansion), and the mean (or median, ``counts``) feature count."""
    names: dict[str, None] = {}
    for readings in window:
        names.update(dict.fromkeys(readings))
    combine = statistics.median if statistic == "median" else _mean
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
