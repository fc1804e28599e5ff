"""Walls from the tau field: which side a wall is on and where it vanishes.

A region's tau says how soon, not where: a robot yawed at a wall on its left sees the
wall's far part across the image centre, in the right ROIs, and a law that takes the
ROI's side for the wall's turned left into it (issue 12: single wall left, 0.9 m off
and yawed 0.3 rad at it, 4 of 12 hit it in the first 2 s). For a plane, though, 1/tau
is linear in the image x coordinate (``WallFit``), so a straight-line fit over a
region's features gives the wall's side and its vanishing bearing. 1/tau is fitted,
not tau: it is proportional to the flow, so its noise is additive, and it goes through
zero at the vanishing point where tau is unbounded.

Measured on rendered frames (tests/plugins/platforms/test_sim_wallfit.py: navigate.yaml's
perception driven straight along a 3.0 m corridor, yawed 0.3 rad at its left wall,
ROIs fl, l and fr): the fitted side is the true one in every fit, 167 on the bernoulli
texture and 130 on posters, and the vanishing bearing is within 0.030 and 0.047 rad
(median) of the corridor's direction. The inner ROI on the side the corridor vanishes
to sees both walls' far parts about the vanishing point there, where one plane does
not fit (1/tau is V-shaped); its fits are right half the time.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Iterable, Sequence

import numpy as np

from tauframe.config.settings import Classify
from tauframe.core.types import FloatArray, Readings, WallFit

#: the fewest features, and the narrowest spread of normalised x, that fix a line
MIN_FEATURES = 5
MIN_SPREAD = 0.05
#: the slope must be this many standard errors from zero
MIN_T = 3.0
#: Huber reweightings after the least-squares start (4 took half the time of 8)
ITERATIONS = 4
#: a fit whose vanishing bearing is farther than this is a wall ahead, not one to follow
MAX_BEARING = 1.0
#: a wall fitted across the image centre vanishes at least this far the other way
CROSSING_RAD = 0.1


def fit_wall(xn: FloatArray, tau: FloatArray, huber_k: float = 1.345) -> WallFit | None:
    """1/tau = a + b xn fitted robustly (Huber-weighted least squares) to the
    features at normalised image x ``xn`` (about the tau centre); None when there are
    too few or they are bunched in x."""
    ok = np.isfinite(tau) & (tau > 0.0) & np.isfinite(xn)
    xn, tau = xn[ok], tau[ok]
    if len(xn) < MIN_FEATURES or float(xn.max() - xn.min()) < MIN_SPREAD:
        return None
    inv = 1.0 / np.maximum(tau, 1e-3)
    w = np.ones(len(xn))
    a = b = 0.0
    for _ in range(ITERATIONS):  # weighted least squares in closed form: two unknowns
        sw = float(w.sum())
        mx, my = float(w @ xn) / sw, float(w @ inv) / sw
        dx = xn - mx
        sxx = float(w @ (dx * dx))
        if sxx <= 0.0:
            return None
        b = float(w @ (dx * (inv - my))) / sxx
        a = my - b * mx
        e = np.abs(inv - a - b * xn)
        sigma = max(1.4826 * float(np.median(e)), 1e-9)
        w = np.minimum(1.0, huber_k * sigma / np.maximum(e, 1e-12))
    if not (math.isfinite(a) and math.isfinite(b)):
        return None
    # the slope's standard error, from the residuals' robust spread (a few gross
    # outliers must not hide the slope): a sign no surer than MIN_T of it is noise (a
    # sparse wall's features bunched on one poster; a region about the vanishing
    # point, where 1/tau is near zero everywhere)
    sigma = 1.4826 * float(np.median(np.abs(inv - a - b * xn)))
    spread = float(((xn - xn.mean()) ** 2).sum())
    if spread <= 0.0 or abs(b) < MIN_T * sigma / math.sqrt(spread):
        return None
    return WallFit(a, b, float(np.median(xn)))


#: a heading-free tau more than this many times the measured one (or less than its
#: inverse) means the fit and the region's value disagree: the value is kept
MAX_PARALLEL_RATIO = 3.0


def parallel_tau(fit: WallFit, tau: float) -> float | None:
    """The tau a region reading ``tau`` off the wall ``fit`` would read at the same
    image position if the robot ran parallel to that wall: 1 / (|(a, b)| |x|), with x
    the fitted features' median position (``fit.x``; where it is not known, where the
    fitted line gives the region's value, x = (1/tau - a) / b). Why: a region's tau
    mixes the wall's distance with the heading (yawed at the wall it reads the near
    part, so a set point taken then is held later as a distance too close);
    |(a, b)| = v / d is the distance alone, and from every feature, not the median's
    one (a sparse single wall's outer ROI read 3-27 s along a wall 3.7 s away, seed
    6104). For the wall parallel (a = 0) it is about ``tau`` itself. None where the
    fit and the value disagree by more than ``MAX_PARALLEL_RATIO``, or the position
    is the vanishing point."""
    if not (math.isfinite(tau) and tau > 0.0) or fit.b == 0.0:
        return None
    x = abs(fit.x) if math.isfinite(fit.x) else abs((1.0 / tau - fit.a) / fit.b)
    if x <= 0.0:
        return None
    par = 1.0 / (math.hypot(fit.a, fit.b) * x)
    if not MAX_PARALLEL_RATIO**-1 <= par / tau <= MAX_PARALLEL_RATIO:
        return None
    return par


def combine(fits: Sequence[WallFit]) -> WallFit | None:
    """The window's fit: the median of each coefficient over the frames that had one."""
    if not fits:
        return None
    xs = [f.x for f in fits if math.isfinite(f.x)]
    x = statistics.median(xs) if xs else math.nan
    return WallFit(statistics.median(f.a for f in fits), statistics.median(f.b for f in fits), x)


def level(readings: Readings, name: str, side: float) -> float | None:
    """``name``'s tau with the heading taken out (``parallel_tau``) where its plane fit
    is of the wall on ``side`` and one a robot can run along (within ``MAX_BEARING``);
    else its value as read (a region seeing the other side's wall across the image
    centre, or the wall ahead, or fitting none). None without a value."""
    r = readings.get(name)
    if r is None or r.value is None or not math.isfinite(r.value) or r.value <= 0.0:
        return None
    wall = r.wall
    if wall is None or wall.side != side or abs(wall.bearing) > MAX_BEARING:
        return float(r.value)
    par = parallel_tau(wall, float(r.value))
    return float(r.value) if par is None else par


def heading_error(readings: Readings) -> float | None:
    """The corridor's vanishing bearing (rad, left positive) from both walls' fits: the
    mean of each side's ``wall_bearing`` that has one."""
    found = [b for side in (1.0, -1.0) if (b := wall_bearing(readings, side)) is not None]
    return sum(found) / len(found) if found else None


def walls(readings: Readings, names: Iterable[str] | None = None) -> list[tuple[WallFit, int]]:
    """The fits (with their feature counts) of the ROIs in ``names`` (all by default)
    that have a value and a fit a wall can be followed by."""
    out = []
    for name, r in readings.items():
        if names is not None and name not in names:
            continue
        if r.wall is not None and r.value is not None and abs(r.wall.bearing) <= MAX_BEARING:
            out.append((r.wall, r.count))
    return out


def wall_side(
    readings: Readings, names: Iterable[str] | None = None, share: float = 0.75
) -> float | None:
    """+1 (left) or -1 (right) when at least ``share`` of the fitted features of these
    ROIs put their wall on that side; None when there is no fit or no such majority."""
    fits = walls(readings, names)
    total = sum(n for _, n in fits)
    if total <= 0:
        return None
    left = sum(n for f, n in fits if f.side > 0) / total
    if left >= share:
        return 1.0
    if 1.0 - left >= share:
        return -1.0
    return None


def wall_bearing(readings: Readings, side: float | None) -> float | None:
    """The vanishing bearing (rad, left positive) of the wall on ``side``: the
    count-weighted median over the ROIs whose fit puts their wall there (``None``:
    over every fit, whichever side it puts its wall on)."""
    return weighted_median(
        [(f.bearing, n) for f, n in walls(readings) if side is None or f.side == side]
    )


def weighted_median(values: list[tuple[float, int]]) -> float | None:
    """The count-weighted median of (value, count) pairs, or None without any: one
    ROI's fit of a few features must not outvote a neighbour's of many."""
    if not values:
        return None
    values = sorted(values)
    half, acc = sum(n for _, n in values) / 2.0, 0
    for value, n in values:
        acc += n
        if acc >= half:
            return value
    return values[-1][0]


def one_wall(readings: Readings, cfg: Classify) -> float | None:
    """Both sides read, but one side's ROIs see the other side's wall across the image
    centre (their plane fits put it there, ``crossing``): that wall's side, else None.
    Why: yawed at a wall, its near part fills the outer ROI and its far part shows in
    the other side's inner ROI, and "both sides read" made it a corridor whose
    balancing law, with no pair complete, drove straight into it (single wall left,
    realistic, 3.0 m, 0.9 m / 0.3 rad off, seed 6105: both fits on the left wall)."""
    lw, rw = wall_side(readings, cfg.left or []), wall_side(readings, cfg.right or [])
    if lw != -1.0 and fitted_side(readings, -1.0, cfg.right or []) == 1.0:
        return 1.0
    if rw != 1.0 and fitted_side(readings, 1.0, cfg.left or []) == -1.0:
        return -1.0
    return None


def fitted_side(
    readings: Readings, seen_side: float, names: Iterable[str] | None = None
) -> float | None:
    """The side the fits of ``names`` put their wall on, where a view of ``seen_side``
    can show it: that side itself, or the other one ``crossing``; else None."""
    side = wall_side(readings, names)
    if side is None or (side != seen_side and not crossing(readings, side)):
        return None
    return side


def seen_across(readings: Readings, cfg: Classify, side: float) -> bool:
    """Whether the wall on ``side`` (+1 left) is seen across the image centre: the
    other side's ROIs fit it there (``fitted_side``, as ``one_wall`` reads it), on at
    least ``ACROSS_FEATURES`` features. Only a robot yawed at that wall sees it so."""
    other = (cfg.right if side > 0 else cfg.left) or []
    if not other or fitted_side(readings, -side, other) != side:
        return False
    return sum(n for f, n in walls(readings, other) if f.side == side) >= ACROSS_FEATURES


#: seen_across: the fewest features of the fits that put the wall across (twice a
#: fit's minimum: one small fit is noise)
ACROSS_FEATURES = 10


def crossing(readings: Readings, side: float, least: float = CROSSING_RAD) -> bool:
    """Whether the wall fitted on ``side`` is seen across the image centre: then it
    converges and vanishes on the other side, at least ``least`` (``CROSSING_RAD``)
    from the heading (a wall can show on the far side of the centre only so; a fit that puts
    the wall across without that is a noisy sign)."""
    bearing = wall_bearing(readings, side)
    return bearing is not None and -side * bearing >= least


#: crossing_time: a fit whose wall vanishes at least this far from the heading runs
#: across the way (a corner's oblique or end wall), not along it
ACROSS_RAD = 0.5


def crossing_time(readings: Readings) -> float | None:
    """When the heading meets a wall the plane fits show running across the way: the
    fitted line's 1/tau at the image centre (``a``: the time-to-transit straight
    ahead, with no feature there), the second smallest over the ROIs whose fit
    vanishes ``ACROSS_RAD`` or more from the heading; None with fewer than two such
    ROIs. Why: a 135 degree corner's oblique wall was fitted in ``fl`` and ``l``
    (vanishing 0.7-0.85 rad to the right, crossing the path 5.5 s ahead, then 3 s)
    while the centre ROI had no features, and no cue classified the turn: the
    corridor law drove 2.5 m past the centre line's corner into it (L 135, skid-steer,
    realistic, 3.85 m, seed 6106). Two ROIs must agree: one fit's intercept can be
    noise."""
    times = sorted(
        1.0 / r.wall.a
        for r in readings.values()
        if r.wall is not None
        and r.value is not None
        and r.wall.a > 0.0
        and abs(r.wall.bearing) >= ACROSS_RAD
    )
    return times[1] if len(times) >= 2 else None


def yaw_to_wall_ahead(readings: Readings) -> float | None:
    """The heading's yaw (rad, left positive) from the normal of the wall straight
    ahead, read from the plane fits that put a wall across the way (vanishing more than
    ``MAX_BEARING`` from the heading): the count-weighted median of
    ``sign(bearing) * pi/2 - bearing``; None without such a fit.

    Why: a wall square to the corridor, met with the heading yawed by psi, has
    1/tau = (cos psi + xn sin psi) / D, so its fit vanishes at pi/2 - psi; the wall ahead
    of a T or a corner then reads farther on the side the robot is yawed towards, and
    the mirrored taus say "more room there" about the yaw, not the room. At the quick
    form's T junctions (seeds 0-2, T left's 28 free-margin ties at the junction) the
    fits gave the simulated yaw within 0.05 rad at 20 and within 0.1 at 23 (median
    0.02; the worst -0.53 for -0.19). A heading yawed more than pi/2 - MAX_BEARING
    (0.57 rad) puts the wall ahead within MAX_BEARING, where it cannot be told from an
    oblique wall, and gives None (held-out seed 8: one T tie at -0.58 rad)."""
    return weighted_median(
        [
            (math.copysign(math.pi / 2.0, r.wall.bearing) - r.wall.bearing, r.count)
            for r in readings.values()
            if r.wall is not None
            and r.value is not None
            and r.wall.a > 0.0  # a wall ahead: its 1/tau straight ahead is positive
            and abs(r.wall.bearing) > MAX_BEARING
        ]
    )
