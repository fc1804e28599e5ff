"""The supervisor driven by scripted ROI readings: classes, rules, dwell, blind
fallback, sense/act timing in seconds, and the finite-and-saturated guarantee."""

from __future__ import annotations

import itertools
import math
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydantic import ValidationError
from tauframe.plugins.controllers.single_wall import SingleWall, SingleWallConfig
from tauframe.plugins.controllers.tau_balancing import TauBalancing, TauBalancingConfig
from tauframe.plugins.controllers.turn import Turn, TurnConfig
from tauframe.plugins.rois.paper5 import Paper5, Paper5Config

from tauframe.config.settings import Classify, SupervisorConfig
from tauframe.core.pipeline import Pipeline, check_references
from tauframe.core.stages import Controller
from tauframe.core.supervisor import Supervisor, average_readings, classify
from tauframe.core.types import Command, ControlState, Readings, RoiReading
from tauframe.errors import ConfigError
from tauframe.extend.registry import Registry

SIDES = {"left": ["l", "fl"], "right": ["r", "fr"], "centre": "c"}
NAMES = ("fl", "l", "c", "r", "fr")


def rd(*taus: float | None) -> dict[str, RoiReading]:
    """Readings of fl, l, c, r, fr in that order; None: too few features."""
    values = dict(zip(NAMES, taus, strict=True))
    return {n: RoiReading(n, v, 0 if v is None else 30) for n, v in values.items()}


CORRIDOR = rd(2.0, 4.0, 20.0, 4.5, 2.5)  # tau_l < tau_r: a little left of the centre
TURN = rd(2.0, 5.0, 1.5, 3.0, 1.0)  # small central tau
WALL_LEFT = rd(1.0, 2.0, None, None, None)
BLIND = rd(None, None, None, None, None)


def controllers() -> dict[str, Controller]:
    return {
        "balance": TauBalancing(TauBalancingConfig(v=0.5, max_u=1.0, kf=0.2, km=0.1)),
        "corner": Turn(TurnConfig(v=0.25)),
        "wall": SingleWall(SingleWallConfig(roi="fl", side="left", c=1.5, k=1.0, v=0.4)),
    }


RULES = [
    {"when": "corridor", "use": "balance"},
    {"when": "turn", "use": "corner"},
    {"when": "wall_left", "use": "wall"},
]


def supervisor(**overrides: Any) -> Supervisor:
    data: dict[str, Any] = {
        "classify": SIDES,
        "rules": RULES,
        "sense_act": {"enabled": False},
        "dwell_s": 0.0,
    }
    data.update(overrides)
    return Supervisor(SupervisorConfig.model_validate(data), controllers())


def runs(seq: list[str]) -> list[str]:
    """Collapse repeats: the sequence of laws in force."""
    return [x for i, x in enumerate(seq) if i == 0 or seq[i - 1] != x]


# --- classification ------------------------------------------------------------------


CFG = Classify.model_validate(SIDES)


@pytest.mark.parametrize(
    "readings,expected",
    [
        (CORRIDOR, "corridor"),
        (TURN, "turn"),
        (WALL_LEFT, "wall_left"),
        (rd(None, None, 9.0, 3.0, 1.0), "wall_right"),
        (BLIND, "blind"),
        (rd(None, None, 9.0, None, None), "blind"),  # the centre alone cannot steer
        (rd(None, None, 2.0, None, None), "turn"),  # ... but a close wall ahead is a turn
    ],
)
def test_classify_classes(readings: Readings, expected: str) -> None:
    assert classify(readings, CFG) == expected


def test_classify_bad_values_are_no_readings() -> None:
    assert classify(rd(math.nan, -1.0, math.inf, None, None), CFG) == "blind"


def test_classify_min_features_makes_blind() -> None:
    cfg = CFG.model_copy(update={"min_features": 200})
    assert classify(CORRIDOR, cfg) == "blind"  # 150 features in all
    assert classify(CORRIDOR, CFG.model_copy(update={"min_features": 150})) == "corridor"


def test_classify_imbalance_cue_compares_mirrored_rois() -> None:
    cfg = CFG.model_copy(update={"imbalance": 0.5})
    assert classify(CORRIDOR, cfg) == "corridor"
    # l 4 against r 12: |4 - 12| / 16 = 0.5
    assert classify(rd(2.0, 4.0, 20.0, 12.0, 2.5), cfg) == "turn"


def test_classify_jump_cue_needs_the_previous_decision() -> None:
    cfg = CFG.model_copy(update={"jump": 0.5})
    jumped = rd(2.0, 6.5, 20.0, 4.5, 2.5)  # l grew by 62 %
    assert classify(jumped, cfg) == "corridor"
    assert classify(jumped, cfg, previous=CORRIDOR) == "turn"
    assert classify(CORRIDOR, cfg, previous=CORRIDOR) == "corridor"


def test_classify_turn_hysteresis_holds_after_slowing_down() -> None:
    slowed = rd(2.0, 5.0, 5.0, 3.0, 1.0)  # the same end wall seen at half the speed
    assert classify(slowed, CFG) == "corridor"
    assert classify(slowed, CFG, was="turn") == "turn"
    assert classify(rd(2.0, 5.0, 9.0, 3.0, 1.0), CFG, was="turn") == "corridor"


def test_classify_exit_threshold_below_entry_is_an_error() -> None:
    with pytest.raises(ValidationError, match="turn_exit_tau_s"):
        Classify(turn_tau_s=3.0, turn_exit_tau_s=2.0)
    assert Classify(turn_tau_s=10.0).exit_tau_s == 25.0  # the default follows the entry


# --- config ---------------------------------------------------------------------------


def test_blind_shorthand_and_duplicate_rules() -> None:
    assert SupervisorConfig.model_validate({"blind": "slow"}).blind.action == "slow"
    with pytest.raises(ValidationError, match="more than one rule for corridor"):
        SupervisorConfig.model_validate({"rules": [RULES[0], RULES[0]]})


def test_check_references_fills_mirrored_sides_and_keeps_thresholds() -> None:
    sup = SupervisorConfig.model_validate({"classify": {"imbalance": 0.4, "jump": 0.7}})
    filled = check_references(sup, Paper5(Paper5Config()), controllers(), "t.yaml")
    cl = filled.classify
    assert (cl.left, cl.right, cl.centre) == (["l", "fl"], ["r", "fr"], "c")
    assert (cl.imbalance, cl.jump) == (0.4, 0.7)


def test_check_references_rejects_unknown_rule_target() -> None:
    sup = SupervisorConfig.model_validate({"rules": [{"when": "turn", "use": "nope"}]})
    with pytest.raises(ConfigError, match=r"supervisor.rules.0.use: no controller named 'nope'"):
        check_references(sup, Paper5(Paper5Config()), controllers(), "t.yaml")


# --- scenarios --------------------------------------------------------------------------


Timeline = list[tuple[float, dict[str, RoiReading]]]


def script(parts: list[tuple[dict[str, RoiReading], float]], fps: float) -> Timeline:
    """Each part's readings for its duration, at ``fps`` frames per second."""
    out = []
    for readings, duration in parts:
        out.extend([readings] * round(duration * fps))
    return [(i / fps, r) for i, r in enumerate(out)]


SCENARIO = [(CORRIDOR, 1.3), (TURN, 1.3), (WALL_LEFT, 1.3), (BLIND, 1.3)]


def test_scenario_continuous_law_sequence_and_commands() -> None:
    sup = supervisor(dwell_s=0.5)
    decisions = [(t, sup.step(t, r)) for t, r in script(SCENARIO, 20.0)]
    laws = [d.command.law for _, d in decisions]
    envs = [d.env for _, d in decisions]
    assert runs(laws) == ["balance", "corner", "wall", "blind"]
    assert runs(envs) == ["corridor", "turn", "wall_left", "blind"]
    by_law = {d.command.law: d.command for _, d in decisions}
    expected_u = 0.2 * (2.0 - 2.5) + 0.1 * (4.0 - 4.5)  # left of centre: turn right
    assert by_law["balance"].u == pytest.approx(expected_u) and expected_u < 0
    assert by_law["balance"].v == 0.5
    assert by_law["corner"].v == 0.25 and by_law["corner"].u > 0  # left is more open
    assert by_law["wall"].u == pytest.approx(-0.5) and by_law["wall"].v == 0.4
    assert (by_law["blind"].v, by_law["blind"].u) == (0.0, 0.0)
    assert all(d.command.phase == "continuous" for _, d in decisions)


def test_scenario_sense_act_law_per_cycle_and_zero_u_while_sensing() -> None:
    # commit off: this checks one law per cycle as the class changes; a committed turn
    # (the default, tests/core/test_manoeuvre.py) holds "corner" through WALL_LEFT
    sup = supervisor(
        sense_act={"enabled": True, "sense_s": 0.4, "act_s": 0.25, "discard": 0.25},
        commit={"enabled": False},
    )
    parts = [(CORRIDOR, 1.3), (TURN, 1.3), (WALL_LEFT, 1.3), (BLIND, 1.3)]  # two cycles each
    decisions = [(t, sup.step(t, r)) for t, r in script(parts, 30.0)]
    act = [(t, d) for t, d in decisions if d.command.phase == "act"]
    sense = [(t, d) for t, d in decisions if d.command.phase == "sense"]
    assert all(d.command.u == 0.0 for _, d in sense)
    assert runs([d.command.law for _, d in act]) == ["balance", "corner", "wall", "blind"]
    # sense frames drive at the speed of the law in force
    assert {d.command.v for _, d in sense if d.command.law == "corner"} == {0.25}
    for t, d in decisions:
        into = t % 0.65
        if min(abs(into - 0.4), into, 0.65 - into) > 1e-6:  # not on a boundary
            assert d.command.phase == ("sense" if into < 0.4 else "act"), t


@pytest.mark.parametrize("fps", [10.0, 30.0, 60.0])
def test_sense_act_phases_follow_the_clock_not_the_frame_count(fps: float) -> None:
    sup = supervisor(sense_act={"enabled": True, "sense_s": 0.4, "act_s": 0.25, "discard": 0.0})
    frames = script([(CORRIDOR, 2.6)], fps)
    phases = [(t, sup.step(t + 100.0, r).command.phase) for t, r in frames]
    act_time = sum(1 for _, p in phases if p == "act") / fps
    assert act_time == pytest.approx(4 * 0.25, abs=1.5 / fps)
    first_act = min(t for t, p in phases if p == "act")
    assert first_act == pytest.approx(0.4, abs=1.0 / fps + 1e-9)


def test_act_uses_the_sense_window_average_without_the_discarded_transient() -> None:
    sup = supervisor(sense_act={"enabled": True, "sense_s": 0.4, "act_s": 0.25, "discard": 0.25})
    transient = rd(2.0, 40.0, 20.0, 4.5, 2.5)  # wild l during the first 0.1 s
    early = rd(2.0, 3.0, 20.0, 4.5, 2.5)
    late = rd(2.0, 5.0, 20.0, 4.5, 2.5)
    fps = 40.0
    held = []
    for i in range(26):  # one cycle at 40 Hz: 16 sense frames, 10 act frames
        t = i / fps
        readings = transient if t < 0.1 else early if t < 0.25 else late
        if t >= 0.4:
            readings = rd(9.0, 9.0, 20.0, 1.0, 1.0)  # act frames do not change the decision
        d = sup.step(t, readings)
        if d.command.phase == "act":
            held.append(d.command.u)
    kept = [3.0] * 6 + [5.0] * 6  # 0.1 <= t < 0.4 at 40 Hz
    mean_l = sum(kept) / len(kept)
    expected = 0.2 * (2.0 - 2.5) + 0.1 * (mean_l - 4.5)
    assert held and all(u == pytest.approx(expected) for u in held)


def test_dwell_limits_switching_rate() -> None:
    sup = supervisor(dwell_s=0.5)
    t, switches, last = 0.0, [], None
    for i in range(200):  # corridor and one wall alternate every frame at 50 Hz
        d = sup.step(t, CORRIDOR if i % 2 == 0 else WALL_LEFT)
        if d.command.law != last:
            switches.append(t)
            last = d.command.law
        t += 0.02
    gaps = [b - a for a, b in itertools.pairwise(switches)]
    assert len(switches) > 3
    assert min(gaps) >= 0.5 - 1e-9


def test_blind_is_immediate_despite_dwell_and_recovers_immediately() -> None:
    sup = supervisor(dwell_s=10.0)
    assert sup.step(0.0, CORRIDOR).command.law == "balance"
    assert sup.step(0.05, BLIND).command.law == "blind"
    assert sup.step(0.10, CORRIDOR).command.law == "balance"


def test_blind_frame_the_sense_window_discards_keeps_driving() -> None:
    """A frame in a sense window's discarded lead (the body still turning from the act
    phase drops every feature's tau) is not blindness while a law is in force; the
    same frame later in the window is. At 15 Hz: cycles of 0.65 s, the lead 0.1 s."""
    cfg = {"enabled": True, "sense_s": 0.4, "act_s": 0.25, "discard": 0.25}

    def run(blind_at: float) -> list[tuple[float, Command]]:
        sup, out = supervisor(sense_act=cfg), []
        for k in range(30):
            t = k / 15.0
            readings = BLIND if abs(t - blind_at) < 1e-6 else CORRIDOR
            out.append((t, sup.step(t, readings).command))
        return out

    lead = 11 / 15.0  # the second frame of the window begun at 0.65 s (frac 0.17)
    cmds = dict(run(lead))
    assert cmds[lead].phase == "sense" and cmds[lead].law == "balance"
    assert cmds[lead].v > 0.0 and cmds[lead].u == 0.0
    assert all(c.law != "blind" for t, c in cmds.items() if t > 0.0)
    settled = 13 / 15.0  # frac 0.33: past the lead, blind at once
    later = dict(run(settled))
    assert later[settled].phase == "sense" and later[settled].law == "blind"
    # and with nothing in force yet (the first frame), blind is blind wherever it falls
    first = supervisor(sense_act=cfg).step(0.0, BLIND).command
    assert first.law == "blind" and first.v == 0.0


def test_blind_slow_fallback_and_blind_rule() -> None:
    sup = supervisor(blind={"action": "slow", "speed": 0.15})
    cmd = sup.step(0.0, BLIND).command
    assert (cmd.v, cmd.u, cmd.law) == (0.15, 0.0, "blind")
    sup = supervisor(rules=[*RULES, {"when": "blind", "use": "balance"}])
    assert sup.step(0.0, BLIND).command.law == "balance"


def test_unmatched_class_uses_any_rule_then_first_controller() -> None:
    sup = supervisor(rules=[{"when": "any", "use": "wall"}])
    assert sup.step(0.0, CORRIDOR).command.law == "wall"
    assert supervisor(rules=[]).step(0.0, TURN).command.law == "balance"


def test_average_readings_ignores_missing_and_nonfinite() -> None:
    window = [rd(1.0, None, 5.0, 2.0, None), rd(3.0, None, math.nan, 4.0, None)]
    avg = average_readings(window)
    assert avg["fl"].value == 2.0 and avg["l"].value is None and avg["c"].value == 5.0
    assert avg["fl"].count == 30 and avg["l"].count == 0


# --- the guarantee ------------------------------------------------------------------------


class Wild:
    """A law that returns whatever it is told to, to test the supervisor's guard."""

    name = "wild"

    def __init__(self, v: float, u: float, max_u: float | None) -> None:
        self.v, self.u = v, u
        self.config = type("C", (), {"max_u": max_u})() if max_u is not None else None

    def rois(self) -> set[str]:
        return set()

    def command(self, readings: Readings, state: ControlState) -> Command:
        return Command(self.v, self.u, self.name, state.phase)


@pytest.mark.parametrize(
    "v,u,max_u,expected",
    [
        (0.5, math.nan, 1.0, (0.0, 0.0, "nonfinite")),
        (math.inf, 0.1, 1.0, (0.0, 0.0, "nonfinite")),
        (0.5, 7.0, 1.0, (0.5, 1.0, "w")),
        (0.5, -7.0, 2.0, (0.5, -2.0, "w")),
        (0.5, 7.0, None, (0.5, 7.0, "w")),
    ],
)
def test_supervisor_guards_commands(
    v: float, u: float, max_u: float | None, expected: tuple[float, float, str]
) -> None:
    sup = Supervisor(
        SupervisorConfig.model_validate({"classify": SIDES, "sense_act": {"enabled": False}}),
        {"w": Wild(v, u, max_u)},  # type: ignore[dict-item]
    )
    cmd = sup.step(0.0, CORRIDOR).command
    assert (cmd.v, cmd.u, cmd.law) == expected


values = st.one_of(
    st.none(),
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=0.01, max_value=50.0),
)


@settings(max_examples=150, deadline=None)
@given(
    frames=st.lists(
        st.tuples(st.floats(0.0, 0.2), st.lists(values, min_size=5, max_size=5)),
        min_size=1,
        max_size=60,
    ),
    sense_act=st.booleans(),
)
def test_supervisor_commands_always_finite_and_saturated(
    frames: list[tuple[float, list[float | None]]], sense_act: bool
) -> None:
    sup = supervisor(
        rules=[*RULES, {"when": "wall_right", "use": "wall"}],
        sense_act={"enabled": sense_act},
        dwell_s=0.3,
    )
    limits = {name: c.config.max_u for name, c in sup.controllers.items()}  # type: ignore[attr-defined]
    t = 0.0
    for dt, vals in frames:
        t += dt
        cmd = sup.step(t, rd(*vals)).command
        assert math.isfinite(cmd.v) and math.isfinite(cmd.u)
        assert abs(cmd.u) <= limits.get(cmd.law, 0.0)


# --- in the pipeline ------------------------------------------------------------------------


def test_pipeline_frames_carry_phase_env_and_law(registry: Registry) -> None:
    from tauframe.config.model import validate

    data = {
        "platform": {"type": "synthetic", "frames": 24, "fps": 30.0},
        "supervisor": {"sense_act": {"sense_s": 0.4, "act_s": 0.25, "discard": 0.25}},
    }
    pipeline = Pipeline(validate(data, registry, "t.yaml"), registry, "t.yaml")
    seen: list[tuple[float, str, str, str, float]] = []
    pipeline.run(
        lambda r: seen.append(
            (
                r.frame.t,
                r.decision.command.phase,
                r.decision.env,
                r.decision.command.law,
                r.decision.command.u,
            )
        )
    )
    assert len(seen) == 24
    for t, phase, env, law, u in seen:
        into = t % 0.65
        if abs(into - 0.4) > 1e-6:  # frame 12 is on the boundary, up to rounding
            assert phase == ("sense" if into < 0.4 else "act"), t
        # the first frame has no flow yet: blind, and the fallback stops
        assert (law, env) == ("blind", "blind") if t == 0.0 else law == "balance"
        if phase == "sense":
            assert u == 0.0


def test_sense_act_spread_turns_at_the_duty_scaled_u_through_the_whole_cycle() -> None:
    """``steer: spread``: the same heading change per cycle as the paper's act phase
    (u x act_s), spread over sense and act frames, so the body never stops turning."""
    sa = {"enabled": True, "sense_s": 0.4, "act_s": 0.25, "discard": 0.25, "act_until": "time"}
    pulse = supervisor(sense_act=sa, commit={"enabled": False})
    spread = supervisor(sense_act={**sa, "steer": "spread"}, commit={"enabled": False})
    frames = script([(CORRIDOR, 1.95)], 40.0)  # three cycles
    p = [pulse.step(t, r).command for t, r in frames]
    s = [spread.step(t, r).command for t, r in frames]
    u_law = 0.2 * (2.0 - 2.5) + 0.1 * (4.0 - 4.5)
    acts = [c.u for c in p if c.phase == "act"]
    assert len(acts) >= 27 and all(u == pytest.approx(u_law) for u in acts)
    assert {c.u for c in p if c.phase == "sense"} == {0.0}
    scaled = u_law * 0.25 / 0.65
    assert all(c.u == pytest.approx(scaled) for c in s if c.phase == "act")
    after_first = [c for t, c in zip([t for t, _ in frames], s, strict=True) if t >= 0.4]
    assert all(c.u == pytest.approx(scaled) for c in after_first)  # sense frames too
    assert all(c.u == 0.0 for c in s[:16])  # nothing decided yet: straight
    # the same heading change per cycle: integrate u over the frames
    assert sum(c.u for c in s[16:42]) == pytest.approx(sum(c.u for c in p[16:42]), rel=0.1)


def test_sense_act_spread_commit_steer_full_turns_a_commit_at_full_u_through_the_cycle() -> None:
    """``commit_steer: full``: a committed turn is not scaled by the duty cycle
    (a lagging body would barely turn at it); its u goes on through the sense window.
    Balancing corrections before it are still spread."""
    sa = {"enabled": True, "sense_s": 0.4, "act_s": 0.25, "act_until": "time", "steer": "spread"}
    frames = script([(CORRIDOR, 1.3), (TURN, 1.7)], 40.0)
    spread = supervisor(sense_act=sa)
    full = supervisor(sense_act={**sa, "commit_steer": "full"})
    s = [(spread.step(t, r).command, spread.manoeuvre is not None) for t, r in frames]
    f = [(full.step(t, r).command, full.manoeuvre is not None) for t, r in frames]
    committed = [i for i, (_, m) in enumerate(f) if m]
    assert committed and committed == [i for i, (_, m) in enumerate(s) if m]
    first = committed[0]
    assert f[first][0].phase == "act" and f[first][0].law == "corner"
    u_full = f[first][0].u
    assert abs(u_full) >= 0.5  # commit.min_u
    for i in committed:  # act and sense frames alike
        assert f[i][0].u == pytest.approx(u_full)
        assert s[i][0].u == pytest.approx(u_full * 0.25 / 0.65)
    assert {c.phase for c, _ in f[first:]} == {"act", "sense"}
    pulse = supervisor(sense_act={**sa, "commit_steer": "pulse"})
    p = [(pulse.step(t, r).command, pulse.manoeuvre is not None) for t, r in frames]
    assert [i for i, (_, m) in enumerate(p) if m] == committed
    for i in committed:  # the paper's act phase inside the manoeuvre, straight sensing
        want = u_full if p[i][0].phase == "act" else 0.0
        assert p[i][0].u == pytest.approx(want)
    before = [c.u for c, _ in f[16:first]]  # the corridor's balancing, still spread
    assert before and before == [c.u for c, _ in s[16:first]]
    assert abs(before[0]) < 0.1


def test_sense_act_spread_leaves_a_turn_in_place_at_its_rate() -> None:
    sa = {"enabled": True, "sense_s": 0.4, "act_s": 0.25, "steer": "spread", "act_until": "time"}
    sup = supervisor(sense_act=sa, blind={"action": "recover", "speed": 0.3, "rotate_u": 0.5})
    cmds = [sup.step(t, r).command for t, r in script([(TURN, 0.65), (BLIND, 3.0)], 40.0)]
    turning = [c for c in cmds if c.v == 0.0 and c.u != 0.0]
    assert turning and all(abs(c.u) == pytest.approx(0.5) for c in turning)


def test_sense_act_spread_sense_frames_stop_on_a_stop_and_need_the_last_decision() -> None:
    from tauframe.config.settings import SenseAct
    from tauframe.core.clock import SenseActClock

    spread = SenseActClock(SenseAct(steer="spread"))
    held = Command(1.0, 0.2, "balance", "act")
    assert spread.sense_u(held, 0.5) == 0.2
    assert spread.sense_u(held, 0.0) == 0.0  # a stop is not turned into a turn in place
    assert spread.sense_u(None, 0.5) == 0.0  # no decision from the last cycle
    assert spread.sense_u(Command(0.0, 0.5), 0.3) == 0.0  # a turn in place is not carried on
    assert SenseActClock(SenseAct()).sense_u(held, 0.5) == 0.0  # pulse: straight
