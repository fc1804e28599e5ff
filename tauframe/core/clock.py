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
from tauframe.core.types import Command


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

    def act_command(self, command: Command, committed: bool = False) -> Command:
        """The decided command as the act phase sends it. Under ``steer: spread`` a
        turn made while driving is sent at u x act_s / (sense_s + act_s) and kept
        through the next sense window (``sense_u``): the heading change the paper's
        act phase makes (u x act_s), spread over the cycle, so the body never stops
        turning. A turn in place is not spread (it is a search, not a steering
        correction), nor, with ``commit_steer: full`` or ``pulse``, a committed
        manoeuvre's (``committed``), so that a body that answers its command late still
        makes the corner. Under ``pulse`` the command is the decision's."""
        sa = self.config
        if sa.steer != "spread" or command.v <= 0 or (committed and sa.commit_steer != "spread"):
            return command
        u = command.u * sa.act_s / (sa.sense_s + sa.act_s)
        return Command(command.v, u, command.law, command.phase)

    def sense_u(self, held: Command | None, v: float, committed: bool = False) -> float:
        """The turn rate of a sense frame sent at speed ``v``: 0 under ``pulse`` (the
        paper's straight sensing). Under ``spread``, the last act phase's u (``held``,
        None when that decision is not the last cycle's), so the body goes on turning
        while the camera is held still; a stop (v = 0) stays a stop, since a turn in
        place would make the readings that follow ones sensed at rest (no tau). A
        committed manoeuvre's (``committed``) under ``commit_steer: pulse`` senses
        straight."""
        sa = self.config
        if sa.steer != "spread" or held is None or held.v <= 0 or v <= 1e-3:
            return 0.0
        if committed and sa.commit_steer == "pulse":
            return 0.0
        return held.u
