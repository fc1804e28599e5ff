"""The supervisor's memory across decisions: measured heading, committed manoeuvres,
blind recovery.

Why committed: a turn classified from one sense window is otherwise undone by the
next one. Slowing down for the turn doubles every tau, and a body that responds
slowly has barely started turning by then, so the next window looks like a corridor
again and the corridor law drives on into the outer wall (issue 12). A manoeuvre is
therefore held, in the direction chosen once, until an exit condition holds.

The heading is what the platform measures (``Frame.motion``: a gyro's yaw rate,
integrated here, or an odometry heading), never ground truth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from tauframe.config.settings import SupervisorConfig
from tauframe.core.approach import inner_room, stopped_short
from tauframe.core.classify import History
from tauframe.core.direction import (
    along_wall,
    open_side_rule,
    pair_sums,
    sharp_corner,
)
from tauframe.core.types import Command, Motion, Readings
from tauframe.core.wallfit import crossing, wall_bearing, yaw_to_wall_ahead


def wrap(a: float) -> float:
    """An angle difference in (-pi, pi]."""
    return math.atan2(math.sin(a), math.cos(a))


class HeadingTracker:
    """The measured heading, unwrapped: odometry's heading if the platform gives one,
    else the integral of its yaw rate. ``value`` is None until something is measured.

    The yaw rate at a frame describes the interval that ended at that frame, so it is
    integrated over the time since the previous frame."""

    def __init__(self) -> None:
        self.value: float | None = None
        self._t: float | None = None
        self._odom: float | None = None

    def update(self, t: float, motion: Motion | None) -> None:
        if motion is not None and motion.heading is not None and math.isfinite(motion.heading):
            if self._odom is not None and self.value is not None:
                self.value += wrap(motion.heading - self._odom)
            elif self.value is None:
                self.value = 0.0
            self._odom = motion.heading
        elif motion is not None and motion.yaw_rate is not None and math.isfinite(motion.yaw_rate):
            if self.value is None:
                self.value = 0.0
            elif self._t is not None and t > self._t:
                self.value += motion.yaw_rate * (t - self._t)
        self._t = t


class YawResponse:
    """How much of a commanded turn the body delivers: the measured heading change
    over the commanded one (u x dt), over the last ``horizon_rad`` commanded. A
    skid-steer body slips: at 0.3 m/s it turns at about a quarter of the commanded
    rate, so a committed turn at that speed sweeps four times the radius a unicycle
    does and clips the inner corner of a 135 degree L (issue 12). ``ratio`` is None
    until ``min_rad`` has been commanded."""

    def __init__(self, horizon_rad: float = 1.5, min_rad: float = 0.3) -> None:
        self.horizon_rad, self.min_rad = horizon_rad, min_rad
        self.commanded = self.measured = 0.0

    def update(self, u: float, dt: float, turned: float | None) -> None:
        """``u``: the command in force over the last ``dt``; ``turned``: the measured
        heading change over it (None: nothing measured)."""
        if turned is None or dt <= 0.0 or abs(u) < 0.2:
            return
        self.commanded += abs(u) * dt
        self.measured += turned * (1.0 if u > 0 else -1.0)
        if self.commanded > self.horizon_rad:
            keep = self.horizon_rad / self.commanded
            self.commanded, self.measured = self.horizon_rad, self.measured * keep

    @property
    def ratio(self) -> float | None:
        if self.commanded < self.min_rad:
            return None
        return min(max(self.measured / self.commanded, 0.0), 1.0)


@dataclass(frozen=True)
class Manoeuvre:
    """A committed turn: started at ``t0`` and measured heading ``h0`` (None without a
    measured yaw), turning towards ``direction`` (+1 left, -1 right); ``target``: the
    turn that makes it parallel to the wall it turns away from (``fitted_target``),
    where that wall was fitted."""

    t0: float
    h0: float | None
    direction: float
    target: float | None = None
    rule: str = ""  # what chose the direction (choose_direction_rule)
    #: the least heading change before it may end, where not the default
    #: (``commit.approach_open_rad``: a turn begun past its opening)
    least: float | None = None

    def turned(self, heading: float | None) -> float | None:
        """|heading change| since the start, or None without a measured heading."""
        if heading is None or self.h0 is None:
            return None
        return abs(heading - self.h0)


@dataclass(frozen=True)
class Recovery:
    """Blind after readings that were not free: rotate in place towards ``direction``
    from ``t0`` / heading ``h0`` until the rotation is done and features are back."""

    t0: float
    h0: float | None
    direction: float

    def rotated(self, t: float, heading: float | None, rate: float) -> float:
        """The rotation so far: measured where possible, else rate x time."""
        if heading is not None and self.h0 is not None:
            return abs(heading - self.h0)
        return rate * (t - self.t0)


def choose_direction(*args: Any, **kwargs: Any) -> float:
    """A new manoeuvre's direction: :func:`choose_direction_rule`'s, without its rule."""
    return choose_direction_rule(*args, **kwargs)[0]


def choose_direction_rule(
    t: float,
    opened: dict[str, float],
    ended: tuple[float, float, float | None] | None,
    readings: Readings,
    hist: History | None,
    config: SupervisorConfig,
    avoid: bool = False,
    driven: float | None = None,
) -> tuple[float, str]:
    """A new manoeuvre's direction and the name of the rule that chose it (what
    ``tauframe resupervise --rules`` tallies against the corners), in order: with
    ``commit.along_wall``, unless the manoeuvre ``avoid``s a near surface
    (``close``: away from it is ``open_side``'s), away from the one side
    whose outer ROI still sees a wall running along the path
    (``direction.along_wall``); the last manoeuvre's, if it ended within
    ``continue_s`` having turned less than ``continue_max_rad`` (a corner taken in
    two goes, not the next corner of an S), unless the wall ahead is on that side
    and converges (``converging``: then the other way); a side whose wall was seen
    to end (``opened``: side -> when, ``openings.Openings``) within ``memory_s``
    and not forgotten since (``forget_open_s``), both within ``tie_s`` of
    each other a T (``prefer``; with none set, ``open_side``), else the latest;
    else ``open_side`` of the readings — with ``commit.reverse_min_m``, a single-side
    rule's choice against a turn that ended within ``continue_s``, ``driven`` (metres
    commanded since) less than that, keeps the last turn's way."""
    c = config.commit
    recent = {k: w for k, w in opened.items() if t - w <= c.memory_s}
    if c.along_wall and not avoid:
        # yawed 0.3 rad at a wall 0.5 m away, the start's turn saw the far wall along
        # the path and turned into the near one (5 of 11 first decisions)
        side = along_wall(readings, config.classify)
        if side is not None:
            return side, "along_wall"
    last = ended if ended is not None and t - ended[0] <= c.continue_s else None
    if last is not None:
        short = stopped_short(last[2], c)
        if short and converging(readings, last[1]):
            return -last[1], "continue_converging"  # carried on, it would turn into the wall ahead
        if short:
            return last[1], "continue"  # the last turn, stopped short: carry on the same way
    if len(recent) == 2 and abs(recent["left"] - recent["right"]) <= c.tie_s:
        # both ended: a T, the setting's, unless the taus clearly show more room on
        # one side (an S's next corner, whose two rises came close together)
        score = free_score(readings, config, level=c.free_level and c.prefer is not None)
        if c.free_margin is not None and abs(score) >= c.free_margin:
            return (1.0 if score > 0 else -1.0), "tie_free_margin"
        if c.prefer is None:
            # no branch asked: two openings close together away from a T are mostly
            # one real and one a sparse wall's gap, and the readings tell them apart
            # where a fixed side cannot (12 of 12 such ties in S, U, Z and L worlds of
            # the suite's seed 4000, every world kind's seed 6108 and the gaze
            # suite's seeds 40-59; a fixed left was right in 4)
            d, rule = open_side_rule(readings, config.classify, hist, c.fallback_side, avoid)
            return d, "tie/" + rule
        return (1.0 if c.prefer == "left" else -1.0), "tie_prefer"
    if recent:  # one wall ended (the latest): an L's open side
        if len(recent) == 2:  # both, not together: a sharp corner's shape decides first
            sharp = sharp_corner(readings, config.classify)
            if sharp is not None:
                return sharp, "opened_both/sharp_corner"
        return (1.0 if max(recent, key=lambda k: recent[k]) == "left" else -1.0), "opened"
    d, rule = open_side_rule(readings, config.classify, hist, c.fallback_side, avoid)
    little = c.reverse_min_m is not None and driven is not None and driven < c.reverse_min_m
    if last is not None and little and rule in SINGLE_SIDE and d != last[1]:
        # one side's few features, seen straight after a rotation in place, against
        # the turn the robot is in: at 135 degree corners a turn ended blind 1.0-1.4 rad
        # in, the fallback rotated on, and the first view (one ROI, 6-9 features of the
        # wall ahead) turned it back (quick form: 5 of 5 such reversals the wrong way).
        # It holds when the turn ``avoid``s a near surface too: facing the new leg's
        # outer wall close is such a view, and it is where the reversals were measured
        return last[1], "continue_single_side"
    return d, "open_side/" + rule


#: open_side's rules that read one side only (``commit.reverse_min_m``)
SINGLE_SIDE = ("one_side_fit", "one_side_seen")

#: converging: the wall's vanishing bearing at least this far to the other side, rad
CONVERGING_RAD = 0.3


def converging(readings: Readings, side: float) -> bool:
    """Whether the wall whose plane fits put it on ``side`` runs across the way ahead
    towards the other side (it vanishes ``CONVERGING_RAD`` or more that way): turning
    towards ``side`` turns into it. Why: a corner taken "in two goes" carries the last
    turn's direction on, but a manoeuvre that overshot faces a wall on its own side.
    An off-centre start near-turned 0.6 rad right off its left wall, faced the right
    wall 0.3-0.9 rad yawed, carried the right turn on twice and drove into it (L left,
    skid-steer, 3.0 m, 0.9 m / 0.3 rad off, seed 6106: the fits read the right wall
    vanishing 0.54, 0.58 and 0.88 rad to the left, heading -0.31, -0.63, -0.88).
    At an L taken in two goes the wall on the turn's side is the new leg's inner one,
    which diverges; a wall that is not followable (``MAX_BEARING``) is not read. It is
    ``wallfit.crossing`` with a larger margin, and the walls fitted on both sides
    together (their count-weighted median bearing) must vanish that way too: walls
    that run along one corridor vanish together, and one ROI's fit of a few features
    is noise where the others disagree. A centre fit of 6 features vanishing 0.36 rad
    right, against 110 in the right ROIs showing their wall vanishing 0.16-0.24 rad
    left, turned a 90-degree corner back the way it came (L left, unicycle,
    bernoulli, 3.85 m, centred, suite seed 1: a timeout)."""
    together = wall_bearing(readings, None)
    agree = together is not None and -side * together >= CONVERGING_RAD
    return agree and crossing(readings, side, CONVERGING_RAD)


def fitted_target(readings: Readings, direction: float) -> float | None:
    """How far a turn towards ``direction`` must go to run parallel to the wall it turns
    away from: that wall's vanishing bearing, where its plane fits put it on the other
    side and it vanishes ``MIN_TARGET_RAD`` or more towards ``direction`` (converging);
    else None. Why: a wall met at an angle needs a turn of that angle, not a corner's.
    An off-centre start yawed 0.29 rad at its left wall began a committed turn (the
    wall within ``near_m``) that had to reach 0.5 rad, overshot to face the right wall
    0.3-0.6 rad yawed, and so on, wall to wall (L left, skid-steer, 3.0 m, 0.9 m / 0.3
    rad off, seed 6106; its left wall fitted vanishing 0.32 rad to the right). At a
    corner the wall turned away from is a side wall nearly parallel to the heading, so
    the corner keeps ``min_heading_rad``, and the exit still needs room ahead."""
    b = wall_bearing(readings, -direction)
    if b is None or direction * b < MIN_TARGET_RAD:
        return None
    return abs(b)


#: fitted_target: a bearing nearer the heading than this is a wall run along, not met
MIN_TARGET_RAD = 0.1


def free_score(readings: Readings, config: SupervisorConfig, level: bool = False) -> float:
    """sum(left - right) / sum(left + right) over the mirrored pairs that both have a
    tau: positive, more room on the left. 0 without such a pair. With ``level``
    (``commit.free_level``, a T's branch asked), the taus levelled for the yaw from the
    wall ahead where its fits show one (``pair_sums`` with ``psi``). Why only then: at an
    L, S, U or Z corner the yaw towards the opening is itself a cue (the balancing
    law turns towards a side as its wall ends): in the quick form's S, U, Z and right
    L (seeds 0-2) the unlevelled score chose 59 of the 60 ties judged at a corner the
    corner's way; levelled (with the bound below), 47 of the 59 fell under free_margin. At
    the Ts the score was the off-centre starts' yaw (0.14-0.40 rad): it chose the
    branch not asked in 26 of 28, and levelled, no T tie passed free_margin."""
    score, total = pair_sums(readings, config.classify)
    raw = score / total if total > 0.0 else 0.0
    psi = yaw_to_wall_ahead(readings) if level else None
    if psi is None:
        return raw
    score, total = pair_sums(readings, config.classify, psi)
    levelled = score / total if total > 0.0 else 0.0
    # levelling may only take away: one ROI's noisy fit across the way gave a yaw of
    # 0.21-0.52 rad where the robot was yawed 0.03-0.09, and the levelled score
    # chose a branch the raw one did not (realistic walls, 2 of 288 T runs). No pair
    # that could be levelled (no fitted x: a log older than wall_x) is 0 too: the
    # heading is known to be yawed at a wall ahead, so the raw score is no evidence
    # of room and the branch asked stands
    if levelled * raw <= 0.0:
        return 0.0
    return raw if abs(raw) < abs(levelled) else levelled


def bend(
    cmd: Command,
    readings: Readings,
    direction: float,
    config: SupervisorConfig,
    max_u: object,
    response: float | None = None,
) -> Command:
    """A law's command bent to a committed manoeuvre: its direction, at least
    ``min_u`` (within the law's ``max_u``), stopped when an inner ROI is within
    ``stop_tau_s``, no faster than ``commit.speed`` — times the body's measured
    ``response`` (``YawResponse.ratio``) with ``commit.match_radius``, so that a
    body that delivers a quarter of the turn rate also drives at a quarter of the
    speed: the radius it sweeps is the commanded one."""
    c = config.commit
    u = direction * max(cmd.u * direction, c.min_u)
    if isinstance(max_u, int | float) and max_u >= 0:
        u = max(-float(max_u), min(float(max_u), u))
    v = cmd.v
    nearest_tau = inner_room(readings, config, 1.0)  # at 1 m/s: metres are seconds
    if c.stop_tau_s is not None and nearest_tau is not None and nearest_tau < c.stop_tau_s:
        v = 0.0
    if c.speed is not None:
        scale = 1.0
        if c.match_radius is not None and response is not None:
            scale = max(response, c.match_radius)
        v = min(v, c.speed * scale)
    return Command(v, u, cmd.law, cmd.phase)
