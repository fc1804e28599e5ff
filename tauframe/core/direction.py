"""Which way to turn at a corner: ``open_side`` and the cues it reads.

The direction is chosen once per manoeuvre, from the readings of the window that
classified the turn (:mod:`tauframe.core.manoeuvre`). It is apart from the
classifier because it answers a different question with different evidence: not
whether the way ahead is closing, but where it opens (docs/control.md, "Choosing
the direction").
"""

from __future__ import annotations

import math

from tauframe.config.settings import Classify
from tauframe.core.classify import History, emptied, outer_roi, seen, usable
from tauframe.core.types import Readings
from tauframe.core.wallfit import MAX_BEARING, fitted_side


def along_wall(readings: Readings, cfg: Classify) -> float | None:
    """The open side, +1 left or -1 right, when exactly one side's outermost ROI fits
    a wall on its own side running along the heading (plane fit within
    ``ALONG_RAD``): that side is closed, so the turn goes the other way. None when
    neither or both do.

    Why: approaching an L, the closed side's outer ROI still sees its side wall,
    parallel to the path, while the open side's looks through the opening at the
    far wall, square to it, or sees nothing. Unlike the taus this does not depend on
    the yaw: a wall ahead yawed 0.06 rad reads a few per cent farther on the side
    yawed towards, which is where the pair comparisons turned (issue 12, every world
    kind, seed 6106: 23 of 111 directions at a corner wrong; this cue fired on 23 of
    the 111, right on all 23, 5 of them where the rules had been wrong). The caller
    does not ask it when the turn avoids a near surface: then the far side's wall
    runs along the path too (``choose_direction_rule``'s ``avoid``)."""
    found = [side for side in (1.0, -1.0) if closed(readings, cfg, side)]
    return -found[0] if len(found) == 1 else None


def closed(readings: Readings, cfg: Classify, side: float) -> bool:
    """Whether ``side``'s (+1 left, -1 right) outermost ROI has a reading whose plane
    fit puts a wall on that side within ``ALONG_RAD`` of the heading."""
    bearing = own_wall(readings, cfg, side)
    return bearing is not None and abs(bearing) < ALONG_RAD


def own_wall(readings: Readings, cfg: Classify, side: float) -> float | None:
    """The vanishing bearing of the wall that ``side``'s outermost ROI, with a reading,
    fits on its own side and a robot can follow (``wallfit.MAX_BEARING``), or None.
    The outer ROIs: an inner one at a right-angled corner often fits the wall ahead,
    at 0.9-1 rad (quick form, posters: three 90 degree corners turned the wrong way on
    such a fit when ``sloped_corner`` read every ROI)."""
    name = outer_roi(cfg, "left" if side > 0 else "right")
    r = readings.get(name) if name is not None else None
    if r is None or r.wall is None or usable(readings, name) is None:
        return None
    ok = r.wall.side == side and abs(r.wall.bearing) <= MAX_BEARING
    return r.wall.bearing if ok else None


def nearest(readings: Readings, names: list[str] | None) -> float | None:
    """The smallest usable tau of ``names`` (one side's ROIs), or None."""
    taus = [v for n in names or [] if (v := usable(readings, n)) is not None]
    return min(taus) if taus else None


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
    """Which way to turn, +1 left or -1 right (:func:`open_side_rule` without its rule)."""
    return open_side_rule(readings, cfg, history, prefer)[0]


def open_side_rule(
    readings: Readings,
    cfg: Classify,
    history: History | None,
    prefer: str = "left",
    avoid: bool = False,
) -> tuple[float, str]:
    """Which way to turn, +1 left or -1 right, chosen once per manoeuvre, and the name
    of the rule that chose it (``tauframe resupervise --rules`` tallies them).

    In order: a sharp corner's shape (``sharp_corner``); one outer ROI empty and the
    other looking through an opening (``through_opening``); with ``slope_rad``, a
    sharp corner's shape in the walls' plane fits (``sloped_corner``), unless the turn
    ``avoid``s a near surface (``approach.close``: the robot yawed at a wall, whose
    near part's fit is the slope; at the suite's off-centre starts it turned into
    it); the outermost mirrored
    pair that both have a reading, if they differ by ``OUTER_MARGIN`` of their sum;
    the mirrored pairs together (turn towards the larger taus: the side that is
    farther away); a side that emptied since the last decision (its wall ended); with
    one side reading: towards it if its nearest reading is at least ``SEEN_FARTHER`` x
    the centre's tau (a near, featureless surface ahead), else away from the wall its
    plane fit shows, else the side with no reading (nothing close there); a side whose
    nearest reading is ``NEARER`` times nearer than the other's (its wall is there);
    an outer ROI empty with every inner pair reading (``one_outer_empty``); the pairs'
    sum however small; ``prefer``. A missing reading alone is weak evidence of an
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
        return sharp, "sharp_corner"
    through = through_opening(readings, cfg)
    if through is not None:
        return through, "through_opening"
    sloped = None if avoid else sloped_corner(readings, cfg)
    if sloped is not None:
        return sloped, "sloped_corner"
    pairs = list(zip(cfg.left or [], cfg.right or [], strict=False))
    for ln, rn in reversed(pairs):  # the outermost pair that both read
        lv, rv = usable(readings, ln), usable(readings, rn)
        if lv is not None and rv is not None:
            if abs(lv - rv) >= OUTER_MARGIN * (lv + rv):
                return (1.0 if lv > rv else -1.0), "outer_pair"
            break
    score, total = pair_sums(readings, cfg)
    if total > 0.0 and abs(score) >= 0.02 * total:
        return (1.0 if score > 0 else -1.0), "pair_sums"
    gone = emptied(readings, cfg, history) if cfg.empty is not None else set()
    if len(gone) == 1:
        return (1.0 if "left" in gone else -1.0), "emptied"
    has_left, has_right = seen(readings, cfg.left), seen(readings, cfg.right)
    if has_left != has_right:
        names = (cfg.left if has_left else cfg.right) or []
        taus = [v for n in names if (v := usable(readings, n)) is not None]
        centre = usable(readings, cfg.centre)
        if centre is not None and taus and min(taus) >= SEEN_FARTHER * centre:
            # the seen side reads farther than what is ahead: the heading points at a
            # near surface that recedes towards that side (a robot yawed at a wall whose
            # texture shows nothing); along a corridor or into an L the sides always read
            # nearer than the centre, so the empty side is the opening only then. Before
            # the seen side's plane fit: where that fit finds the seen side's own, far
            # wall (the only case where the two rules differ), turning away from it
            # turned into the near one (an off-centre start yawed 0.3 rad at its wall,
            # 0.16 m of clearance, both bodies: one_side_fit at the first decision, a
            # collision at 1.2 s)
            return (1.0 if has_left else -1.0), "one_side_farther"
        wall = fitted_side(readings, 1.0 if has_left else -1.0)
        if wall is not None:
            return -wall, "one_side_fit"  # away from the seen wall, on its side by its plane fit
        return (-1.0 if has_left else 1.0), "one_side_seen"
    if has_left and has_right:  # both read, but not in a mirrored pair
        near_l, near_r = nearest(readings, cfg.left), nearest(readings, cfg.right)
        assert near_l is not None and near_r is not None  # both sides read
        if max(near_l, near_r) >= NEARER * min(near_l, near_r):
            return (1.0 if near_l > near_r else -1.0), "nearer_side"
        side = one_outer_empty(readings, pairs)
        if side is not None:
            return side, "one_outer_empty"
    if total > 0.0 and score != 0.0:
        return (1.0 if score > 0 else -1.0), "pair_sums_small"
    return (1.0 if prefer == "left" else -1.0), "prefer"


def through_opening(readings: Readings, cfg: Classify) -> float | None:
    """+1 / -1 when every inner mirrored pair reads, exactly one outermost ROI reads, and
    it reads at least as far as the centre (``OPEN_AHEAD`` to ``OPEN_AHEAD_MAX`` x): it
    looks through an opening at the new leg's far wall; None otherwise.

    Why: a side wall in an outer ROI (26-43 degrees off the axis for the paper's five)
    lies at most (w/2) / tan(26 deg), about 2 half-widths, ahead, nearer than the wall
    ahead that the centre reads when a turn is classified (3.5-4 s at 1 m/s), and its
    median nearer still. The other outer ROI being empty says little — a featureless
    closed wall leaves it so — and ``one_outer_empty`` read it as the opening.
    Replayed on the decisions near a corner of the robustness suite's seed 4000 (nine
    corner worlds) and of every world kind's seeds 6106 and 6107, the reading side was
    the open one in all 13 such views away from a T (at a T both are; 3 of 6 were the
    branch asked for); the rule changed 7 choices, 6 to the corner's way, 1 T branch
    away from it. At 0.96 x (an S's second corner, seed 6104) the reading side was
    the closed one, hence 1.0. Above 2 x the view is not of the wall ahead (robots
    yawed 2 rad mid-turn: open and closed sides alike); with an inner ROI empty too
    the view is of something near, not of a corner (an obstacle on one side)."""
    left, right = cfg.left or [], cfg.right or []
    empty = one_outer_empty(readings, list(zip(left, right, strict=False)))
    c = usable(readings, cfg.centre)
    if empty is None or c is None:
        return None  # no such view, or an inner ROI empty too: something near
    seen = usable(readings, (right if empty > 0 else left)[-1])
    if seen is None or not OPEN_AHEAD * c <= seen <= OPEN_AHEAD_MAX * c:
        return None
    return -empty


def sloped_corner(readings: Readings, cfg: Classify) -> float | None:
    """+1 (left) or -1 (right) when the outer ROIs' plane fits show the two side walls
    converging ahead by at least ``cfg.slope_rad`` (the right wall's vanishing bearing
    minus the left one's, each outer ROI's fit on its own side: ``own_wall``), that
    side's wall deviating more from the heading than the other's and its outer ROI
    reading nearer than the other outer ROI, and the other side closed: none of its
    ROIs not looking at the sloped wall reads more than ``SLOPE_CLOSED`` x as far as
    the sloped wall or the centre do. None otherwise, or when off.

    Why: past 90 degrees the new leg's outer wall comes back on the open side, so
    that side's outer ROI reads *nearer* and the outer pair turns the wrong way;
    ``sharp_corner`` reads the shape from the taus alone, and misses it where an ROI
    is empty or the slope is just under its bound. The walls' bearings show it
    directly: the closed side's wall runs along the corridor (its bearing is the
    heading's error), the returning wall vanishes towards the closed side. Measured
    on the quick form's 135 degree L (seeds 0-2): the outer pair chose 34 of its
    committed turns near the corner, 24 of them the wrong way; at the approach's
    start the open side's fits vanished 0.34-0.85 rad more towards the closed side
    than the closed side's did. A 45 degree corner the other way shows the same
    slope, but there the other side's outer ROI looks down the new leg (no wall of
    its own side, or one parallel to the sloped one), hence the closed side's test.
    An inner ROI of the closed side may see the sloped wall across the centre (its
    fit says so): it is read as the sloped wall's."""
    if cfg.slope_rad is None:
        return None
    lb, rb = own_wall(readings, cfg, 1.0), own_wall(readings, cfg, -1.0)
    if lb is None or rb is None or rb - lb < cfg.slope_rad:  # parallel: 0, whatever the yaw
        return None
    if abs(lb) == abs(rb):
        return None
    side = 1.0 if abs(lb) > abs(rb) else -1.0  # the wall deviating more is the sloped one
    sides = ("left", "right") if side > 0 else ("right", "left")  # the sloped one first
    near, far = (usable(readings, outer_roi(cfg, k)) for k in sides)
    if near is None or far is None or near >= far:
        # the open side reads nearer (``sharp_corner``); a heading yawed towards the
        # closed side by half the slope swaps which bearing is larger, not this
        return None

    def on_sloped(name: str) -> bool:  # the ROI's fit puts its wall on the sloped side
        wall = readings[name].wall
        return wall is not None and wall.side == side

    taus = {n: v for n in readings if (v := usable(readings, n)) is not None}
    reach = max([v for n, v in taus.items() if on_sloped(n) or n == cfg.centre], default=None)
    names = (cfg.right if side > 0 else cfg.left) or []
    other = [taus[n] for n in names if n in taus and not on_sloped(n)]
    if not other or reach is None or max(other) > SLOPE_CLOSED * reach:
        return None
    return side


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
    left_o, left_i, c, right_i, right_o = (
        usable(readings, n) for n in (left[-1], left[0], cfg.centre, right[0], right[-1])
    )
    if left_i is None or right_i is None:
        return None
    left_near = left_i < right_i
    near_far = ((left_o, left_i), (right_o, right_i))
    (no, ni), (fo, fi) = near_far if left_near else near_far[::-1]
    if no is None or (not cfg.sharp_partial and (c is None or fo is None)):
        return None
    if not no < ni or fi < SHARP_SLOPE * ni:
        return None
    if fo is not None and (not fo < fi or fo > SHARP_OUTER * no):
        return None
    # with no centre reading (sharp_partial), the far inner ROI's slope is bounded instead
    if c is None:
        return (1.0 if left_near else -1.0) if fi <= SHARP_NO_CENTRE * ni else None
    ahead = ni < c < fi * 1.05 and fi <= SHARP_AHEAD * c
    return (1.0 if left_near else -1.0) if ahead else None


def pair_sums(readings: Readings, cfg: Classify, psi: float | None = None) -> tuple[float, float]:
    """sum(left - right) and sum(left + right) over the mirrored pairs that both have a
    tau: the first positive, more room on the left. With ``psi``, each tau is levelled
    for a heading yawed ``psi`` from the wall ahead's normal
    (``wallfit.yaw_to_wall_ahead``): times ``cos psi + xn sin psi``, xn the normalised
    image x of the ROI's fitted features (its mirror's, negated, when it has no fit),
    so that a wall square to the corridor reads alike on both sides whatever the yaw
    and only room beyond it (a new leg seen through an opening) makes a side read
    farther; a pair with no fit on either side is then left out."""
    score = total = 0.0
    for ln, rn in zip(cfg.left or [], cfg.right or [], strict=False):
        lv, rv = usable(readings, ln), usable(readings, rn)
        if lv is None or rv is None:
            continue
        if psi is not None:
            xl, xr = fit_x(readings, ln), fit_x(readings, rn)
            if xl is None:
                if xr is None:
                    continue
                xl = -xr
            if xr is None:
                xr = -xl
            lv *= math.cos(psi) + xl * math.sin(psi)
            rv *= math.cos(psi) + xr * math.sin(psi)
        score, total = score + lv - rv, total + lv + rv
    return score, total


def fit_x(readings: Readings, name: str) -> float | None:
    """The median normalised image x of ``name``'s fitted features, or None: where the
    ROI's tau was read, which the levelling needs (the ROI layout is not known here)."""
    r = readings.get(name)
    x = r.wall.x if r is not None and r.wall is not None else math.nan
    return None if math.isnan(x) else x


#: along_wall: an outer ROI's fitted wall within this of the heading runs along the path
ALONG_RAD = 0.15
#: sloped_corner: the closed side reads at most this many times as far as the sloped
#: wall or the centre (its wall runs to where the sloped one meets it; an opening's
#: view down a new leg reads far beyond)
SLOPE_CLOSED = 1.25
#: sharp_corner: the far inner ROI at least this many times the near one (a sloping wall)
SHARP_SLOPE = 1.3
#: sharp_corner: the far outer ROI at most this many times the near one (no opening seen)
SHARP_OUTER = 2.0
#: sharp_corner: the far inner ROI at most this many times the centre
SHARP_AHEAD = 1.5
#: sharp_corner without a centre reading: the far inner ROI at most this x the near one
SHARP_NO_CENTRE = 1.8
#: through_opening: the one outer ROI that reads, at least this many times the centre
OPEN_AHEAD = 1.0
#: through_opening: and at most this many times
OPEN_AHEAD_MAX = 2.0
#: open_side: the seen side reads at least this many times the centre's tau
SEEN_FARTHER = 1.5
#: open_side: the outermost pair decides when it differs by this fraction of its sum
#: (1.1 x); a frontal wall seen by both outer ROIs reads this far apart at about 4 degrees of yaw
OUTER_MARGIN = 0.05
#: open_side: without a mirrored pair, one side's nearest reading this many times the
#: other's is the closed side
NEARER = 1.5
