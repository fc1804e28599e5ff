"""The supervisor: sense/act timing, environment classification, law selection.

Why sense/act: rotation adds flow that carries no depth information, so the paper
steers in short turns ("act") between straight segments ("sense") whose tau is
trusted. Timing is in seconds of the platform clock — the reference code counted
camera messages, which changes the behaviour whenever the frame rate does.

A decision (class -> rule -> law -> command) is taken once per cycle, at the first
act frame, from the average of the sense window, and held for the whole act phase;
with sense/act off every frame is a decision. Sense frames drive straight at the
speed of the law in force (``steer: spread``: turning on at the act's spread u, for
a camera stabilised through the window). A law's ``command`` is also called on
sense frames, with ``state.phase == "sense"``, only for that speed: its u is
discarded, and a stateful law must treat the call as a dry run.
``state.extras["selected_at"]`` is the time the law was last switched in, so a law
can tell a fresh engagement from a continuation.

Whatever a law returns, the command leaving here is finite and within the law's own
``max_u`` (where its config has one); a non-finite command becomes a stop.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from tauframe.config.settings import SupervisorConfig
from tauframe.core.approach import Approach, approach_ended, close, inner_room, near, room_ahead
from tauframe.core.blind import BlindFallback
from tauframe.core.classify import (
    History,
    average_readings,
    classify,
    free_distance,
    usable,
)
from tauframe.core.clock import SenseActClock
from tauframe.core.governor import speed_cap
from tauframe.core.manoeuvre import (
    HeadingTracker,
    Manoeuvre,
    YawResponse,
    bend,
    choose_direction_rule,
    fitted_target,
)
from tauframe.core.openings import Openings
from tauframe.core.stages import Controller
from tauframe.core.types import Command, ControlState, Motion, Readings
from tauframe.core.wallgate import WallGate
from tauframe.core.wallmemory import WallMemory
from tauframe.core.window import ReadingWindow

__all__ = ["ENVIRONMENTS", "Decision", "Supervisor", "average_readings", "classify", "usable"]

ENVIRONMENTS = ("corridor", "wall_left", "wall_right", "turn", "blind")
#: a blind frame measures the way ahead after this many straight commands in a row:
#: the first frames after a rotation in place read 1-2.5 s where the truth was 19-50 s
#: (every world kind, seeds 6104 and 6105), and stopped creeps that were safe
STRAIGHT_FRAMES = 3


@dataclass(frozen=True)
class Decision:
    command: Command
    env: str
    committed: bool = False  # a committed manoeuvre's (``sense_act.commit_steer``)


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
        self.clock = SenseActClock(config.sense_act)
        self._law: str | None = None  # the law in force; None: undecided or blind
        self._blind = False
        self._selected_at = -math.inf
        self._window: list[Readings] = []
        self._window_cycle = -1
        self._decided_cycle = -1
        self._held: Decision | None = None
        self._last_readings: Readings | None = None
        self._last_env: str | None = None
        self._last_t = 0.0
        self._last_v = 0.0  # the speed the last decision's window was sensed at
        self._v = 0.0  # the speed of the last command sent
        self._u = 0.0  # and its turn rate
        self._straight_n = 0  # commands in a row that drove straight on
        self._t_prev: float | None = None
        self._travel = 0.0  # metres commanded since the last readings that were not blind
        self._odo = 0.0  # metres commanded since the start (commit.approach_open_m)
        # headway_s / unseen_speed: the speed limit of the last decision; before the
        # first one nothing has been seen, so unseen_speed holds
        self._v_cap = math.inf if config.unseen_speed is None else config.unseen_speed
        self.heading = HeadingTracker()
        self.yaw = YawResponse()  # the fraction of commanded turns the body delivers
        self.manoeuvre: Manoeuvre | None = None
        self.blind = BlindFallback(config)
        self._seen: Readings | None = None  # the last readings that were not blind
        self._free_m = math.inf  # how far ahead they showed free space
        b = config.blind
        self.walls = None if b.wall_margin_m is None else WallMemory(b.wall_margin_m, b.wall_keep_s)
        self._turned_to: float | None = None  # the direction of the last manoeuvre
        self.openings = Openings()  # where the side walls were seen to end
        self._ended: tuple[float, float, float | None] | None = None  # when, way, how far
        self._ended_odo = 0.0  # the odometer there (commit.reverse_min_m)
        self._exits = 0  # decisions in a row that would end the manoeuvre
        self.approach = Approach()  # a classified turn driven towards (commit.approach_m)
        self._last_h: float | None = None  # the measured heading at the last decision
        self.wall_gate = WallGate(config.classify)
        #: a stabilised camera's heading relative to the body (tauframe/core/gaze.py),
        #: passed to the laws as ``state.extras["camera_pan"]``; None: a fixed camera
        self.camera_pan: float | None = None
        sa = config.sense_act  # continuous only:
        self._window_c = ReadingWindow(sa.window_s, sa.min_fraction)

    # -- classification and selection ------------------------------------------------
    def history(self, t: float) -> History | None:
        """The last decision's readings, as the cues that compare decisions need them."""
        if self._last_readings is None:
            return None
        scale = self._last_v / self._v if self._v > 0.0 and self._last_v > 0.0 else 1.0
        return History(self._last_readings, t - self._last_t, scale)

    def classify(self, readings: Readings, t: float | None = None) -> str:
        """The class of ``readings`` given the last decision (no state is changed)."""
        hist = self.history(t if t is not None else self._last_t + 0.65)
        return classify(readings, self.config.classify, was=self._last_env, history=hist)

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

    def commit(self, t: float, env: str, readings: Readings, hist: History | None) -> str:
        """The class after the committed manoeuvre: "turn" while one is held. A new one
        starts on "turn", with its direction chosen here, once (``choose_direction_rule``);
        it ends when it has turned enough (measured, or ``min_dwell_s`` without a yaw
        measurement) and ``exit_windows`` decisions in a row no longer say "turn", or
        unconditionally at its maxima."""
        c = self.config.commit
        if not c.enabled:
            return env
        m, h = self.manoeuvre, self.heading.value
        if m is None:
            self._exits = 0
            still = c.rise_max_turn_rad is None or h is None or self._last_h is None
            if not still and abs(h - self._last_h) < c.rise_max_turn_rad:  # type: ignore[operator]
                still = True  # a rise while the heading changed is the view moving, not a wall
            moving = not self._at_rest()
            self.openings.odometer = self._odo
            self.openings.observe(
                t, readings, hist, self.config, moving and still, turning=moving and not still
            )
            if env == "turn" or self.approach.active:
                if not self.approach.active:  # chosen once, when the turn is classified
                    o, e = self.openings.sides, self._ended
                    avoid = close(readings, self.config, self._v)  # a near surface, not a corner
                    driven = None if e is None else self._odo - self._ended_odo
                    self.approach.direction, self.approach.rule = choose_direction_rule(
                        t, o, e, readings, hist, self.config, avoid=avoid, driven=driven
                    )
                ended = approach_ended(self._ended, c)
                side = "left" if self.approach.direction > 0 else "right"
                past = self.openings.driven_since(side, t, c.memory_s)
                step = self.approach.step(
                    t, env, readings, self.config, self._v, ended, past, self._odo
                )
                if step == "approach":
                    return "turn"
                if step == "start":
                    d = self.approach.direction
                    aim = fitted_target(readings, d) if c.fit_target else None
                    least = c.approach_open_rad if self.approach.past_open else None
                    self.manoeuvre = Manoeuvre(t, h, d, aim, self.approach.rule, least)
                    self.openings.clear()
                    self.blind.came_along = (
                        self.blind.course if self.blind.course is not None else h
                    )
                    # the turn from this decision on, whatever this window's class: an
                    # approach ends where the slowed view often reads "corridor", and
                    # its law drove one act phase the wrong way (L 135 left: u -0.64)
                    return env if env == "blind" else "turn"
            return env
        turned = m.turned(h)
        if t - m.t0 >= c.max_s or (turned is not None and turned >= c.max_heading_rad):
            self.manoeuvre = None
            return env
        least = c.min_heading_rad if m.target is None else min(c.min_heading_rad, m.target)
        least = least if m.least is None else m.least
        enough = turned >= least if turned is not None else t - m.t0 >= c.min_dwell_s
        view = env != "turn" if c.exit_on == "class" else env != "blind"
        done = enough and view and room_ahead(readings, self.config, self._v)
        self._exits = self._exits + 1 if done else 0
        if self._exits >= c.exit_windows or (enough and env == "blind"):
            # done; blind here hands over to the blind fallback, which rotates on
            # the same way (``_turned_to``) rather than choosing again
            self.manoeuvre, self._turned_to = None, m.direction
            self._ended, self._ended_odo = (t, m.direction, turned), self._odo
            if env == "turn" and not c.exit_hysteresis:  # judged afresh: turn_tau_s
                env = classify(readings, self.config.classify, history=hist)
            return env
        if env == "blind":  # the fallback turns in place; the manoeuvre waits for features
            return env
        return "turn"

    def _gate_wall(self, env: str, readings: Readings | None = None) -> str:
        """``classify.wall_windows`` (tauframe/core/wallgate.py)."""
        return self.wall_gate.passes(env, readings)

    # -- stepping --------------------------------------------------------------------
    def step(self, t: float, readings: Readings, motion: Motion | None = None) -> Decision:
        """One frame: ``motion`` (the platform's measured yaw rate or heading, if any)
        drives the lag-aware act phases and the exits of committed manoeuvres."""
        before = self.heading.value
        self.heading.update(t, motion)
        h, t_prev = self.heading.value, self._t_prev
        learn = self.config.commit.match_radius is not None  # only its user needs it
        if learn and t_prev is not None and before is not None and h is not None:
            self.yaw.update(self._u, t - t_prev, h - before)
        if self.blind.came_along is None:
            self.blind.came_along = self.heading.value
        if t_prev is not None and self.manoeuvre is None and not self._blind:
            self.blind.track(h, t - t_prev)
        if self._t_prev is not None and t > self._t_prev:
            metres = max(self._v, 0.0) * (t - self._t_prev)  # commanded
            self._travel += metres  # since the last readings that were not blind
            self._odo += metres
            if self.walls is not None:
                self.walls.move(h, max(self._v, 0.0), t - self._t_prev)
        self._t_prev = t
        decision = self._step(t, readings)
        self._v, self._u = decision.command.v, decision.command.u
        straight = self._v > 1e-3 and self._u == 0.0
        self._straight_n = self._straight_n + 1 if straight else 0
        return decision

    def _step(self, t: float, readings: Readings) -> Decision:
        phase, cycle, frac = self.clock.phase(t)
        if phase == "continuous":
            return self.decide(t, self._window_c.add(t, readings), phase)
        if phase == "sense" and self._act_continues(t, cycle):
            assert self._held is not None
            return self._held
        if phase == "sense":
            if cycle != self._window_cycle:  # a new window; an unused old one is stale
                self._window, self._window_cycle = [], cycle
            settled = frac >= self.config.sense_act.discard
            if settled:
                self._window.append(readings)
            env = "blind" if self._at_rest() else self.classify(readings, t)
            # blindness is a safety case: the fallback applies on the frame it is seen,
            # not at the next decision (the next act phase). Not on a frame the window
            # discards, with a law in force: the body still turning from the act phase
            # moves every feature across the image faster than the wall's expansion,
            # the tau stage drops them all, and the stop that followed left the robot
            # rotating in place where no tau can be measured (single walls, skid-steer:
            # the first blind frame of every failing run, 2nd frame of a sense window).
            # A committed manoeuvre's fallback is not that stop but its turn in place,
            # which keeps it off the wall it is turning by: it stays (driven on through
            # the leads, the unicycle hit the wall of a 135 degree corner, seed 6108)
            spun = (
                not settled
                and self._law is not None
                and self.manoeuvre is None
                and not self._at_rest()
            )
            if env == "blind" and "blind" not in self._rules and not spun:
                return Decision(self._blind_command(t, phase, readings), env)
            law = self._law if self._law is not None or self._blind else self.wanted(env)
            if law is None:
                return Decision(self._blind_command(t, phase, readings), env)
            dry = self._run(law, readings, t, phase)
            v = min(dry.v, self._v_cap)
            if self.manoeuvre is not None and self._held is not None and self._held.command.v == 0:
                v = min(v, self.config.blind.speed)  # turning in place: sense slowly
            h = self._held if cycle == self._decided_cycle + 1 else None  # the last cycle's
            u = 0.0 if h is None else self.clock.sense_u(h.command, v, h.committed)
            return Decision(Command(v, u, dry.law, phase), env)
        if self._held is None or cycle != self._decided_cycle:
            window = self._window if self._window_cycle == cycle and self._window else [readings]
            sa = self.config.sense_act
            avg = average_readings(window, sa.statistic, sa.min_fraction)
            # the free space a blind creep may use is the nearest the window saw, not
            # its median: a 5-feature ROI read 2.7 s and 9-13 s by turns off a box's
            # face, the median gave 4.3 m of room, and the creep drove into the box at
            # 2.4 m (open_box, realistic, 3.0 m, seed 6105). The centre's check in
            # free_distance sees the nearest too: one frame of the window with the
            # centre within turn_tau_s leaves no room (rotate, not creep). Sense/act
            # only: continuous control's window gives its median
            near_avg = average_readings(window, "min", sa.min_fraction)
            d = self.decide(t, avg, phase, nearest=near_avg)
            committed = self.manoeuvre is not None and d.env == "turn"
            self._held = Decision(self.clock.act_command(d.command, committed), d.env, committed)
            self._decided_cycle, self._window = cycle, []
            target = self._held.command.u * self.config.sense_act.act_s
            self.clock.act = (t, self.heading.value, target)
        return self._held

    def _act_continues(self, t: float, cycle: int) -> bool:
        """Whether the act phase that just ran out of act_s is held on
        (``SenseActClock.held``): with ``act_until: heading``, during a committed
        manoeuvre or a blind rotation only. Balancing corrections keep act_s: held for
        up to max_act_s at full speed they only delay the next decision."""
        if cycle != self._decided_cycle + 1:
            return False
        turning = self.manoeuvre is not None or (
            self._held is not None and self._held.command.law == "blind"
        )
        return turning and self.clock.held(t, cycle, self.heading.value)

    def decide(
        self, t: float, readings: Readings, phase: str, nearest: Readings | None = None
    ) -> Decision:
        """Classify, commit, select and run the law: one decision. ``nearest``: the
        window's nearest reading per ROI, which bounds a blind creep (else
        ``readings``)."""
        hist = self.history(t)
        raw = classify(readings, self.config.classify, was=self._last_env, history=hist)
        if self._at_rest():
            raw = "blind"
        raw = self._gate_wall(raw, readings)
        if raw in ("corridor", "wall_left", "wall_right") and near(readings, self.config, self._v):
            raw = "turn"
        env = self.commit(t, raw, readings, hist)
        law = self.select(env, t)
        self._last_readings, self._last_env, self._last_t = readings, env, t
        self._last_h = self.heading.value
        self._last_v = self._v
        if raw != "blind":
            self._seen, self._travel = readings, 0.0
            self.blind.seen()
            if self.manoeuvre is not None or env != "turn":
                self._turned_to = None
            room = nearest if nearest is not None else readings
            free = free_distance(room, self.config.classify, self._v, self.config.blind.ahead)
            if self.walls is not None and self.camera_pan is None:  # body-frame fits only
                self.walls.observe(t, readings, self._v)
                free = min(free, self.walls.room(t))
            self._free_m = 0.0 if env == "turn" else free
        if law is None:
            return Decision(self._blind_command(t, phase, readings), env)
        cmd = self._run(law, readings, t, phase)
        if self.manoeuvre is not None and env == "turn":
            cmd = self._committed(cmd, readings)
        elif self.approach.active and env == "turn":  # straight on to the corner
            cmd = Command(min(cmd.v, self.config.commit.approach_speed), 0.0, cmd.law, cmd.phase)
        return Decision(self._governed(cmd, readings), env)

    def _governed(self, cmd: Command, readings: Readings) -> Command:
        """The command under the speed caps (``governor.speed_cap``), the cap kept for
        the next sense window's dry runs."""
        self._v_cap = speed_cap(readings, self.config, self._last_v)
        return Command(min(cmd.v, self._v_cap), cmd.u, cmd.law, cmd.phase)

    def _at_rest(self) -> bool:
        """Whether the readings were sensed turning in place: tau needs translation,
        so what they say is noise (derotation leaves next to no flow); only their
        feature counts mean something. A plain stop is not this: a platform that moves
        on its own (a replay) still gives valid taus then."""
        return self._last_readings is not None and self._v <= 1e-3 and self._u != 0.0

    def _committed(self, cmd: Command, readings: Readings) -> Command:
        assert self.manoeuvre is not None
        if cmd.law not in self.controllers:  # "nonfinite": already a stop
            return cmd
        limit = getattr(getattr(self.controllers[cmd.law], "config", None), "max_u", None)
        d = self.manoeuvre.direction
        return bend(cmd, readings, d, self.config, limit, self.yaw.ratio)

    def _blind_command(self, t: float, phase: str, readings: Readings) -> Command:
        """The fallback (tauframe/core/blind.py): never forward into what was last seen,
        nor into what a frame sensed creeping straight on sees (its taus are distances
        over that speed): nearer than the room left, it is the room left."""
        m, straight = self.manoeuvre, self._straight_n >= STRAIGHT_FRAMES
        ahead = inner_room(readings, self.config, self._v) if straight else None
        if ahead is not None and ahead < self._free_m - self._travel:
            self._free_m, self._travel = ahead, 0.0
        return self.blind.command(
            t,
            phase,
            readings,
            heading=self.heading.value,
            last_seen=self._seen,
            turning=None if m is None else m.direction,
            turned_to=self._turned_to,
            room_m=self._free_m - self._travel,
            ahead_m=ahead,
        )

    def _run(self, law: str, readings: Readings, t: float, phase: str) -> Command:
        ctrl = self.controllers[law]
        extras = {"selected_at": self._selected_at}
        if self._v > 0.0:  # the speed the readings were sensed at (tau is distance / speed)
            extras["sensed_v"] = self._v
        if self.camera_pan is not None:
            extras["camera_pan"] = self.camera_pan
        state = ControlState(t=t, phase=phase, extras=extras)
        cmd = ctrl.command(readings, state)
        v, u = float(cmd.v), float(cmd.u)
        if not (math.isfinite(v) and math.isfinite(u)):
            return Command(0.0, 0.0, "nonfinite", phase)
        limit = getattr(getattr(ctrl, "config", None), "max_u", None)
        if isinstance(limit, int | float) and limit >= 0:
            u = max(-float(limit), min(float(limit), u))
        return Command(v, u, law, phase)
