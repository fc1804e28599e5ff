"""The one-sided class gate (``classify.wall_windows``): a wall_left / wall_right
class only after that many decisions in a row of the same side (docs/control.md,
"Environment classes and the cues").

Why: one one-sided window — a sparse wall's empty ROI, the view mid-corner, an
obstacle — handed the robot to the single-wall law; until the run is long enough the
corridor law, which skips a pair with a missing side and so drives straight, holds.
"""

from __future__ import annotations

from tauframe.config.settings import Classify
from tauframe.core.classify import seen
from tauframe.core.types import Readings
from tauframe.core.wallfit import seen_across


class WallGate:
    """The last raw class, its run length, and whether both sides were ever seen."""

    def __init__(self, cfg: Classify) -> None:
        self.cfg = cfg
        self._env, self._run = "", 0
        self._both_seen = False  # a decision has classed "corridor"

    def passes(self, env: str, readings: Readings | None = None) -> str:
        """``env``, or "corridor" while the gate holds a one-sided class.

        The gate holds only once a decision has seen both sides: before that a
        one-sided view is all there is (a start yawed at a wall that shows nothing
        drove straight on for the three windows and hit it: 3.0 m, 0.9 m / 0.3 rad
        off, 2 of 12 at 1.9 s). Nor does it hold a wall the plane fits put on its
        side from the other side's ROIs, when only they read (``_across``): the robot
        is yawed at that wall, and the corridor law drives on into it. After a blind
        rotation the view flickered between the ROIs' side and the fits' (single wall left,
        realistic, seed 4000: the run of three never came, and the robot drove into
        the wall at 0.5 m/s 0.7 m before the goal; 2 of that world's 4 distinct
        failures, the other 2 are the blind creep's: tauframe/core/wallmemory.py)."""
        self._run = self._run + 1 if env == self._env else 1
        self._env = env
        self._both_seen = self._both_seen or env == "corridor"
        if env in ("wall_left", "wall_right") and self._run < self.cfg.wall_windows:
            side = 1.0 if env == "wall_left" else -1.0
            if self._both_seen and not (readings is not None and self._across(readings, side)):
                return "corridor"
        return env

    def _across(self, readings: Readings, side: float) -> bool:
        """Only the other side's ROIs read, and their fits put the wall on ``side``.
        With both sides reading (``one_wall``'s across view) the gate holds as before:
        passed at once, it handed a robot driving a corridor to the single-wall law
        at every such view (every world kind, seeds 6106 and 6107: 7 runs lost, each
        diverging at such a view)."""
        own = (self.cfg.left if side > 0 else self.cfg.right) or []
        return not seen(readings, own) and seen_across(readings, self.cfg, side)
