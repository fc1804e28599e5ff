"""Where the side walls were seen to end: the opening memory that chooses a turn's way.

An outer ROI whose tau rises by ``commit.open_rise`` between decisions has passed
the end of its wall and looks through the opening (``classify.rose``). Remembered
for ``commit.memory_s``, it tells an L's open side long before the corner, and both
sides together a T. It is apart from the supervisor because it is evidence kept
over time, with its own rules for what enters it and what leaves it.
"""

from __future__ import annotations

from tauframe.config.settings import Classify, SupervisorConfig
from tauframe.core.classify import History, outer_roi, rose, uniform, usable
from tauframe.core.direction import along_wall, closed
from tauframe.core.types import Readings

#: a side's name as the sign the direction rules use (+1 left), and the other side
SIGN = {"left": 1.0, "right": -1.0}
OTHER = {"left": "right", "right": "left"}


class Openings:
    """``sides``: side ("left", "right") -> when its wall was last seen to end."""

    def __init__(self) -> None:
        self.sides: dict[str, float] = {}
        #: side -> the distance driven (the supervisor's odometer) when that side was
        #: first recorded open, kept while it stays in ``sides``
        self.opened_at_m: dict[str, float] = {}
        #: the odometer of the decision being observed (set by the supervisor)
        self.odometer = 0.0
        #: rises not taken (``commit.confirm_rise_s``): side -> (when, the level that
        #: made it a rise: ``1 + open_rise`` times the tau before it)
        self.pending: dict[str, tuple[float, float]] = {}

    def clear(self) -> None:
        """At a manoeuvre's start: its evidence has been used."""
        self.sides, self.pending, self.opened_at_m = {}, {}, {}

    def observe(
        self,
        t: float,
        readings: Readings,
        hist: History | None,
        config: SupervisorConfig,
        record: bool = True,
        turning: bool = False,
    ) -> None:
        """Forget the openings this decision contradicts (whatever ``record``), then,
        if ``record`` (the supervisor's: moving, and not turning), record its rises.

        A rise to a uniform view is the outer ROI finding the wall ahead, not an
        opening, unless the other side has just opened too (a T: both see its far
        wall then), or both rose in this window (a T, whichever side is looked at
        first). The forgetting comes first, so a side forgotten here is no tie for
        the other side's rise: that side's outer ROI sees its wall along the path
        again, which a T's does not.

        ``turning`` (moving, the heading changing): a rise is not taken then, nor one
        to a flat view, but with ``commit.confirm_rise_s`` it is kept pending, and a
        recorded decision within that time that finds the other side alone along a
        wall (``along_wall``), with this side's outer ROI still risen (at least
        ``1 + open_rise`` times its tau before the rise), takes it. Why: an S's
        middle leg is short, and its second corner's wall ended beside the outer ROI
        while the robot still turned out of the first; at the corner both outer ROIs
        saw the end wall and a weak rule chose the way (gaze_fresh.yaml's sense/act,
        seed 41: the right rose at 14.7 s turning 0.24 rad, the along-wall cue said
        right at 15.4-16.7 s, and the robot turned left at 17.3 s). The level: a
        posters wall's outer ROI rose 1.96 -> 2.92 s turning 0.12 rad and fell back
        to 2.18 s; taken, that noise made a T with the real opening on the left and
        turned right (L left, skid-steer, posters, 3.0 m, seed 4000)."""
        c = config.commit
        if c.forget_open_s is not None:
            self.forget_closed(t, readings, config.classify, c.forget_open_s)
        if c.open_rise is None or not (record or turning):
            return
        cfg = config.classify
        sides = rose(readings, cfg, hist, c.open_rise)
        keep = c.confirm_rise_s
        if keep is not None:
            self.pending = {k: p for k, p in self.pending.items() if t - p[0] <= keep + 1e-9}
        if not record:
            if keep is not None:
                self.pend(t, sides, hist, cfg, c.open_rise)
            return
        if keep is not None and self.pending:
            way = along_wall(readings, cfg)
            for side, (_, level) in list(self.pending.items()):
                name = outer_roi(cfg, side)
                now = None if name is None else usable(readings, name)
                if way == SIGN[side] and now is not None and now >= level:
                    self.record(side, t, c.memory_s)
                    del self.pending[side]
        flat_view = uniform(readings, cfg)
        for side in sides:
            other = self.sides.get(OTHER[side])
            tie = len(sides) == 2 or (other is not None and t - other <= c.tie_s)
            if not flat_view or tie:
                self.record(side, t, c.memory_s)
            elif keep is not None:
                self.pend(t, {side}, hist, cfg, c.open_rise)

    def record(self, side: str, t: float, memory_s: float) -> None:
        """``side`` seen to open at ``t``; the odometer kept from its first sighting
        (a rise older than ``memory_s`` is forgotten, so one after it is a first)."""
        last = self.sides.get(side)
        if last is None or t - last > memory_s:
            self.opened_at_m[side] = self.odometer
        self.sides[side] = t

    def driven_since(self, side: str, t: float, memory_s: float) -> float | None:
        """Metres driven since ``side`` was first seen to open, if it is remembered
        open at ``t`` (within ``memory_s`` of its last rise); else None."""
        last, at = self.sides.get(side), self.opened_at_m.get(side)
        if last is None or at is None or t - last > memory_s:
            return None
        return self.odometer - at

    def pend(
        self, t: float, sides: set[str], hist: History | None, cfg: Classify, fraction: float
    ) -> None:
        """Keep these rises pending, each with the level that made it a rise."""
        for side in sides:
            name = outer_roi(cfg, side)
            before = None if hist is None or name is None else hist.before(name)
            if before is not None:
                self.pending[side] = (t, (1.0 + fraction) * before)

    def forget_closed(self, t: float, readings: Readings, cfg: Classify, age_s: float) -> None:
        """``commit.forget_open_s``: forget an opening when, at least ``age_s`` after its
        rise, that side's outer ROI fits a wall on its own side running along the path
        (``closed``): the wall did not end.

        Why: on sparse walls a window's median jumps when a few features leave the
        ROI, and such a rise was remembered for ``memory_s`` and chose the turn, as
        late as 6 s on (docs/control.md, "Why an opening is forgotten", with the
        replayed figures). Past a wall's real end the outer ROI keeps looking through
        the opening until the robot turns, at a far wall across the way or at
        nothing; just after the rise it may still hold features of the wall's last
        metre, hence the age. Decision times carry float error (4.3 - 3.0 <
        1.3), hence the 1e-9."""
        for side, when in list(self.sides.items()):
            if t - when >= age_s - 1e-9 and closed(readings, cfg, SIGN[side]):
                del self.sides[side]
                self.opened_at_m.pop(side, None)
