"""The approach to a classified turn and the room the inner ROIs see ahead.

Why a module of its own: a turn is classified metres before its corner, and how far
the robot drives on before turning (``commit.approach_m``) decides more runs at
corners than the direction does; it keeps its own memory (the room when it began,
the last room read, the odometer) and is read by the manoeuvre, the blind fallback
and the speed governor alike through ``inner_room``.
"""

from __future__ import annotations

import math

from tauframe.config.settings import Commit, SupervisorConfig
from tauframe.core.classify import inner, usable
from tauframe.core.types import Readings

#: an approach is cancelled (a false turn) when the inner ROIs see this many times
#: the room they saw when it began, ``exit_windows`` decisions in a row
APPROACH_FARTHER = 1.5


class Approach:
    """``commit.approach_m``: a classified turn is driven towards before it is turned.

    A turn is classified when the wall ahead is ``turn_tau_s`` away at full speed,
    about 4 m; turned in place there, a corner 3 m wide was turned before its opening
    began. Measured over the committed turns of 936 recorded runs: of those begun
    more than 0.625 corridor widths before the corner, 38 of 203 (19 %) collided
    within 8 s; of those begun later, 21 of 529 (4 %). So the robot drives on
    straight until the inner ROIs see the wall ahead within ``approach_m``. The
    direction is still chosen when the turn is classified (``direction``, set by the
    supervisor): chosen at the end of the approach, close to the corner, where the
    open side's ROIs look into the opening and see little, it went the wrong way more
    often (seed 6104, every world kind: 17 runs lost, 9 of them with a wrong-way
    turn). Blind, or with no reading on the inner ROIs, the turn starts at once, as
    without the setting (with ``commit.approach_reckon`` a bare reading goes on by the
    room last read less the metres driven since); ``exit_windows`` decisions in a row that see
    ``APPROACH_FARTHER`` times the room ahead there was when it began cancel the
    approach (a false turn). With ``commit.approach_open_m`` it also ends once the
    robot has driven that far since the turn's side was first seen to open
    (``past_open``): a 135 degree corner's wall ahead comes within ``approach_m`` only
    7 m past its opening, too late for the turn's radius (docs/control.md)."""

    def __init__(self) -> None:
        self.since: float | None = None
        self.direction = 1.0  # the turn's, chosen when it was classified
        self.rule = ""  # the rule that chose it
        self._room = math.inf  # metres ahead when the approach began
        #: the last room the inner ROIs read in this approach, and the odometer then
        #: (``commit.approach_reckon``)
        self._seen: tuple[float, float] | None = None
        self._farther = 0  # decisions in a row that saw clearly more room than that
        #: whether the last start came with ``commit.approach_open_m``'s distance
        #: reached (whatever else also started it: blind, the wall near, the time)
        self.past_open = False

    @property
    def active(self) -> bool:
        return self.since is not None

    def step(
        self,
        t: float,
        env: str,
        readings: Readings,
        config: SupervisorConfig,
        speed: float,
        ended: float | None = None,
        past_open_m: float | None = None,
        odometer: float | None = None,
    ) -> str:
        """One decision: "approach" (drive on), "start" (turn now) or "cancel".
        ``past_open_m``: metres driven since the turn's side was first seen to open
        (``commit.approach_open_m``); ``odometer``: metres driven since the start
        (``commit.approach_reckon``).
        ``env`` is the class, ``speed`` the one the readings were sensed at, ``ended``
        when the last manoeuvre ended: within ``continue_s`` of it the turn is the same
        corner's and starts at once (an approach driven straight on there, yawed
        0.2 rad off the new corridor, ran 2 m towards its wall). The cancel is judged
        in metres, not by the class: at the approach speed every tau doubles, and a
        corner classified by its flat view read "corridor" half-way there."""
        c = config.commit
        self.past_open = False
        if c.approach_m is None or (ended is not None and t - ended <= c.continue_s):
            self.since = None
            return "start"
        room = inner_room(readings, config, speed)
        if self.since is None:
            self.since, self._farther, self._seen = t, 0, None
            self._room = room if room is not None else math.inf
        if room is not None and odometer is not None:
            self._seen = (room, odometer)
        farther = room is not None and room > APPROACH_FARTHER * self._room
        self._farther = self._farther + 1 if farther else 0
        if self._farther >= c.exit_windows:
            self.since = None
            return "cancel"
        late = t - self.since >= c.approach_max_s
        limit = c.approach_open_m
        self.past_open = limit is not None and past_open_m is not None and past_open_m >= limit
        if room is None and c.approach_reckon and self._seen is not None and odometer is not None:
            room = self._seen[0] - (odometer - self._seen[1])  # dead reckoned from the last
        if env == "blind" or room is None or room <= c.approach_m or late or self.past_open:
            self.since = None
            return "start"
        return "approach"


def inner_room(readings: Readings, config: SupervisorConfig, speed: float) -> float | None:
    """How far ahead the inner ROIs (centre and the nearest of each side) see: their
    smallest tau x the speed they were sensed at; None without a reading."""
    taus = [x for n in inner(config.classify) if (x := usable(readings, n)) is not None]
    return min(taus) * speed if taus else None


def room_ahead(readings: Readings, config: SupervisorConfig, speed: float) -> bool:
    """``commit.exit_free_m``: the inner ROIs see at least that far. Mid-corner both
    sides see walls and the class reads "corridor" although the wall ahead is a
    metre away; a 135 degree corner ended there after 0.6 of its 2.4 rad, and the
    corridor law drove into that wall."""
    need = config.commit.exit_free_m
    room = inner_room(readings, config, speed)
    return need is None or (room is not None and room >= need)


def near(readings: Readings, config: SupervisorConfig, speed: float) -> bool:
    """``commit.near_m``: an inner ROI closer than that. Along a wall parallel to the
    heading the inner ROIs (17.5 degrees for the paper's) see at least 3 x the
    lateral distance ahead, so closer is a surface across the way — the oblique
    wall of a sharp corner, which reads neither flat nor in the centre."""
    need = config.commit.near_m
    room = inner_room(readings, config, speed)
    return need is not None and room is not None and room < need


def close(readings: Readings, config: SupervisorConfig, speed: float) -> bool:
    """The inner ROIs see a surface nearer than ``commit.near_m`` or, with an
    approach, than ``approach_m``: a turn from here avoids it, it is not a corner
    approached from afar, and its way is away from it (``choose_direction_rule``'s
    ``avoid``). An off-centre start yawed 0.3 rad at its wall saw it 0.85 m ahead
    (just past ``near_m``), classed "turn" by the centre's tau, and ``along_wall``
    turned it towards the near wall, because the far one runs along the path (S,
    skid-steer, 3.0 m, 0.9 m / 0.3 rad off, seed 6106: a collision at 1.3 s)."""
    c = config.commit
    limit = max(c.near_m or 0.0, c.approach_m or 0.0)
    room = inner_room(readings, config, speed)
    return room is not None and room < limit


def approach_ended(ended: tuple[float, float, float | None] | None, c: Commit) -> float | None:
    """When the last manoeuvre ended, as ``Approach.step``'s ``continue_s`` reads it:
    with ``commit.approach_continue: short``, only if it turned less than
    ``continue_max_rad`` (a corner stopped short, as for the direction). Why: after a
    completed turn the next corner is a new one; a U's second corner, classified
    2.4 s after the first turn's end, was turned at once 1.2 m before its inner
    corner and hit it. ``ended``: (when, direction, measured turn or None)."""
    if ended is None or (c.approach_continue == "short" and not stopped_short(ended[2], c)):
        return None
    return ended[0]


def stopped_short(turned: float | None, c: Commit) -> bool:
    """A last turn that got less than ``commit.continue_max_rad`` (or unmeasured, or
    no limit set): a corner taken in two goes, whose next turn carries on, both for
    the direction (``choose_direction_rule``) and, with ``approach_continue: short``,
    for the approach."""
    return c.continue_max_rad is None or turned is None or turned < c.continue_max_rad
