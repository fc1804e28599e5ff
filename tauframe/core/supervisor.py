"""The supervisor: sense/act timing, environment classification, law selection.

Why sense/act: rotation adds flow that carries no depth information, so the paper
steers in short turns ("act") between straight segments ("sense") whose tau is
trusted. Timing is in seconds of the platform clock — the reference code counted
camera messages, which changes the behaviour whenever the frame rate does.

A decision (class -> rule -> law -> command) is taken once per cycle, at the first
act frame, from the average of the sense window, and held for the whole act phase;
with sense/act off every frame is a decision. Sense frames drive straight at the
speed of the law in force. A law's ``command`` is also called on sense frames, with
``state.phase == "sense"``, only for that speed: its u is discarded, and a stateful
law must treat the call as a dry run. ``state.extras["selected_at"]`` is the time the
law was last switched in, so a law can tell a fresh engagement from a continuation.

Whatever a law returns, the command leaving here is finite and within the law's own
``max_u`` (where its config has one); a non-finite command becomes a stop.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from tauframe.config.settings import Classify, SupervisorConfig
from tauframe.core.stages import Controller
from tauframe.core.types import Command, ControlState, Readings, RoiReading

ENVIRONMENTS = ("corridor", "wall_left", "wall_right", "turn", "blind")


@dataclass(frozen=True)
class Decision:
    command: Command
    env: str


def usable(readings: Readings, name: str | None) -> float | None:
    """A ROI's tau if it is a positive finite number; anything else is no reading."""
    if name is None:
        return None
    r = readings.get(name)
    if r is None or r.value is None or not math.isfinite(r.value) or r.value <= 0.0:
        return None
    return float(r.value)


def classify(
    readings: Readings,
    cfg: Classify,
    previous: Readings | None = None,
    was: str | None = None,
) -> str:
    """The environment class of one set of readings (docs/control.md).

    ``previous`` (the readings of the last decision) feeds the jump cue, ``was`` (the
    last decision's class) the hysteresis that keeps a turn going once the robot has
    slowed down for it: tau grows as speed drops, so the entry threshold alone would
    end the turn as soon as the turning law's lower speed took effect.
    """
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
    if not has_left and not has_right:
        return "blind"
    if cfg.imbalance is not None:
        for lv, rv in zip(left, right, strict=False):  # extra ROIs on one side: unpaired
            if lv is not None and rv is not None and abs(lv - rv) / (lv + rv) >= cfg.imbalance:
                return "turn"
    if cfg.jump is not None and previous is not None:
        for name in (cfg.left or []) + (cfg.right or []):
            now, before = usable(readings, name), usable(previous, name)
            if now is not None and before is not None and abs(now / before - 1.0) >= cfg.jump:
                return "turn"
    if has_left and has_right:
        return "corridor"
    return "wall_left" if has_left else "wall_right"


def average_readings(window: Sequence[Readings]) -> dict[str, RoiReading]:
    """Per ROI: mean of the usable values over the window (None if there were none),
    and the mean feature count."""
    names: dict[str, None] = {}
    for readings in window:
        names.update(dict.fromkeys(readings))
    out: dict[str, RoiReading] = {}
    for name in names:
        values = [v for r in window if (v := usable(r, name)) is not None]
        counts = [r[name].count for r in window if name in r]
        value = sum(values) / len(values) if values else None
        out[name] = RoiReading(name, value, round(sum(counts) / max(len(counts), 1)))
    return out


class Supervisor:
    def __init__(self, config: SupervisorConfig, controllers: Mapping[str, Controller]) -> None:
        if not controllers:
            raise ValueError("the supervisor needs at least one controller")
        unknown = sorted({r.use for r in config.rules} - set(controllers))
        if unknown:
            raise ValueError(f"rules use unknown controllers: {', '.join(unknown)}")
        self.config = config
        self.controllers = dict(controllers)
        self._rules: dict[str, str] = {r.when: r.use for r in config.rules}
        self._t0: float | None = None
        self._law: str | None = None  # the law in force; None: undecided or blind
        self._blind = False
        self._selected_at = -math.inf
        self._window: list[Readings] = []
        self._window_cycle = -1
        self._decided_cycle = -1
        self._held: Decision | None = None
        self._last_readings: Readings | None = None
        self._last_env: str | None = None

    # -- classification and selection ------------------------------------------------
    def classify(self, readings: Readings) -> str:
        """The class of ``readings`` given the last decision (no state is changed)."""
        return classify(readings, self.config.classify, self._last_readings, self._last_env)

    def wanted(self, env: str) -> str | None:
        """The controller the rules name for ``env``; None means the blind fallback.
        Without a matching rule (or an ``any`` rule) the first controller is used,
        except when blind, which needs an explicit ``blind`` rule."""
        if env in self._rules:
            return self._rules[env]
        if env == "blind":
            return None
        return self._rules.get("any", next(iter(self.controllers)))

    def select(self, env: str, t: float) -> str | None:
        """Switch laws, at most once per ``dwell_s``. Going blind and coming back are
        immediate: the fallback is a safety action and must not wait out a dwell."""
        wanted = self.wanted(env)
        if wanted is None:
            self._law, self._blind = None, True
            return None
        if self._law is None:
            self._law, self._blind, self._selected_at = wanted, False, t
        elif wanted != self._law and t - self._selected_at >= self.config.dwell_s:
            self._law, self._selected_at = wanted, t
        return self._law

    # -- stepping --------------------------------------------------------------------
    def phase(self, t: float) -> tuple[str, int, float]:
        """(phase, cycle number, fraction of the phase elapsed) at time t."""
        sa = self.config.sense_act
        if self._t0 is None:
            self._t0 = t
        if not sa.enabled:
            return "continuous", 0, 0.0
        period = sa.sense_s + sa.act_s
        elapsed = max(t - self._t0, 0.0)
        cycle = int(elapsed // period)
        into = elapsed - cycle * period
        if into < sa.sense_s:
            return "sense", cycle, into / sa.sense_s
        return "act", cycle, (into - sa.sense_s) / sa.act_s

    def step(self, t: float, readings: Readings) -> Decision:
        phase, cycle, frac = self.phase(t)
        if phase == "continuous":
            return self.decide(t, readings, phase)
        if phase == "sense":
            if cycle != self._window_cycle:  # a new window; an unused old one is stale
                self._window, self._window_cycle = [], cycle
            if frac >= self.config.sense_act.discard:
                self._window.append(readings)
            env = self.classify(readings)
            # blindness is a safety case: the fallback applies on the frame it is seen,
            # not at the next decision (the next act phase)
            if env == "blind" and "blind" not in self._rules:
                return Decision(self._blind_command(phase), env)
            law = self._law if self._law is not None or self._blind else self.wanted(env)
            if law is None:
                return Decision(self._blind_command(phase), env)
            dry = self._run(law, readings, t, phase)
            return Decision(Command(dry.v, 0.0, dry.law, phase), env)
        if self._held is None or cycle != self._decided_cycle:
            window = self._window if self._window_cycle == cycle and self._window else [readings]
            self._held = self.decide(t, average_readings(window), phase)
            self._decided_cycle, self._window = cycle, []
        return self._held

    def decide(self, t: float, readings: Readings, phase: str) -> Decision:
        """Classify, select and run the law: one decision."""
        env = self.classify(readings)
        law = self.select(env, t)
        self._last_readings, self._last_env = readings, env
        if law is None:
            return Decision(self._blind_command(phase), env)
        return Decision(self._run(law, readings, t, phase), env)

    def _blind_command(self, phase: str) -> Command:
        b = self.config.blind
        return Command(b.speed if b.action == "slow" else 0.0, 0.0, "blind", phase)

    def _run(self, law: str, readings: Readings, t: float, phase: str) -> Command:
        ctrl = self.controllers[law]
        state = ControlState(t=t, phase=phase, extras={"selected_at": self._selected_at})
        cmd = ctrl.command(readings, state)
        v, u = float(cmd.v), float(cmd.u)
        if not (math.isfinite(v) and math.isfinite(u)):
            return Command(0.0, 0.0, "nonfinite", phase)
        limit = getattr(getattr(ctrl, "config", None), "max_u", None)
        if isinstance(limit, int | float) and limit >= 0:
            u = max(-float(limit), min(float(limit), u))
        return Command(v, u, law, phase)
