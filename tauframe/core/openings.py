"""Where the side walls were seen to end: the opening memory that chooses a turn's way.

An outer ROI whose tau rises by ``commit.open_rise`` between decisions has passed
the end of its wall and looks through the opening (``classify.rose``). Remembered
for ``commit.memory_s``, it tells an L's open side long before the corner, and both
sides together a T. It is apart from the supervisor because it is evidence kept
over time, with its own rules for what enters it and what leaves it.
"""

from __future__ import annotations

from tauframe.config.settings import Classify, SupervisorConfig
from tauframe.core.classify import History, rose, uniform
from tauframe.core.direction import closed
from tauframe.core.types import Readings

#: a side's name as the sign the direction rules use (+1 left), and the other side
SIGN = {"left": 1.0, "right": -1.0}
OTHER = {"left": "right", "right": "left"}


class Openings:
    """``sides``: side ("left", "right") -> when its wall was last seen to end."""

    def __init__(self) -> None:
        self.sides: dict[str, float] = {}

    def clear(self) -> None:
        """At a manoeuvre's start: its evidence has been used."""
        self.sides = {}

    def observe(
        self,
        t: float,
        readings: Readings,
        hist: History | None,
        config: SupervisorConfig,
        record: bool = True,
    ) -> None:
        """Forget the openings this decision contradicts (whatever ``record``), then,
        if ``record`` (the supervisor's: moving, and not turning), record its rises.

        A rise to a uniform view is the outer ROI finding the wall ahead, not an
        opening, unless the other side has just opened too (a T: both see its far
        wall then), or both rose in this window (a T, whichever side is looked at
        first). The forgetting comes first, so a side forgotten here is no tie for
        the other side's rise: that side's outer ROI sees its wall along the path
        again, which a T's does not."""
        c = config.commit
        if c.forget_open_s is not None:
            self.forget_closed(t, readings, config.classify, c.forget_open_s)
        if c.open_rise is None or not record:
            return
        flat_view = uniform(readings, config.classify)
        sides = rose(readings, config.classify, hist, c.open_rise)
        for side in sides:
            other = self.sides.get(OTHER[side])
            tie = len(sides) == 2 or (other is not None and t - other <= c.tie_s)
            if not flat_view or tie:
                self.sides[side] = t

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
