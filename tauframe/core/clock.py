"""Sense/act timing in seconds of the platform clock, and act phases held on.

Why a clock of its own: the reference code counted camera messages, so its phases
changed length with the frame rate. Here a phase is a span of platform time, and an
act phase that has not yet turned the body by what was asked (``act_until:
heading``) is held on, every later phase moving by as much, so that a body slow to
respond turns by the command and not by ``act_s`` (docs/control.md, "Lag-aware act
phases").
"""

from __future__ import annotations

from tauframe.config.settings import SenseAct


class SenseActClock:
    def __init__(self, config: SenseAct) -> None:
        self.config = config
        self._t0: float | None = None
        self._shift = 0.0  # time added to sense/act by act phases held past act_s
        #: the act phase in force: when it began, the measured heading then, and the
        #: heading change it asked for (u x act_s)
        self.act: tuple[float, float | None, float] | None = None

    def phase(self, t: float) -> tuple[str, int, float]:
        """(phase, cycle number, fraction of the phase elapsed) at time t."""
        sa = self.config
        if self._t0 is None:
            self._t0 = t
        if not sa.enabled:
            return "continuous", 0, 0.0
        period = sa.sense_s + sa.act_s
        elapsed = max(t - self._t0 - self._shift, 0.0)
        cycle = int(elapsed // period)
        into = elapsed - cycle * period
        if into < sa.sense_s:
            return "sense", cycle, into / sa.sense_s
        return "act", cycle, min((into - sa.sense_s) / sa.act_s, 1.0)

    def held(self, t: float, cycle: int, heading: float | None) -> bool:
        """Whether the act phase of ``cycle`` - 1, which ran out of act_s at ``t``, is
        held on (``act_until: heading``): until the measured heading change reaches
        ``heading_tolerance`` of what it asked for, or ``max_act_s``. Held, the frame
        at ``t`` is still the act phase's, and the phases after it move later."""
        sa = self.config
        if sa.act_until != "heading" or self.act is None:
            return False
        t_start, h_start, target = self.act
        if heading is None or h_start is None or t - t_start >= sa.max_act_s:
            self.act = None
            return False
        if abs(heading - h_start) >= sa.heading_tolerance * abs(target):
            self.act = None
            return False
        assert self._t0 is not None
        period = sa.sense_s + sa.act_s
        into = (t - self._t0 - self._shift) - cycle * period
        self._shift += max(into, 0.0) + 1e-9  # this frame is still the act phase's
        return True
