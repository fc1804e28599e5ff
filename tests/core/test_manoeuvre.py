"""Committed manoeuvres, lag-aware act phases and the blind fallback (issue 12),
driven by scripted readings and a measured yaw rate (``Motion``)."""

from __future__ import annotations

import math
from typing import Any

import pytest
from tauframe.plugins.controllers.tau_balancing import TauBalancing, TauBalancingConfig
from tauframe.plugins.controllers.turn import Turn, TurnConfig

from tauframe.config.settings import SupervisorConfig
from tauframe.core.manoeuvre import HeadingTracker
from tauframe.core.stages import Controller
from tauframe.core.supervisor import Decision, Supervisor
from tauframe.core.types import Motion, RoiReading

NAMES = ("fl", "l", "c", "r", "fr")
SIDES = {"left": ["l", "fl"], "right": ["r", "fr"], "centre": "c"}
FPS = 15.0


def rd(*taus: float | None) -> dict[str, RoiReading]:
    """Readings of fl, l, c, r, fr in that order; None: too few features."""
    values = dict(zip(NAMES, taus, strict=True))
    return {n: RoiReading(n, v, 0 if v is None else 30) for n, v in values.items()}


CORRIDOR = rd(3.1, 4.7, None, 4.8, 3.0)
CORNER = rd(3.0, 3.1, 2.5, 2.8, 2.7)  # centre within turn_tau_s; left a little farther
BLIND = rd(None, None, None, None, None)


def controllers() -> dict[str, Controller]:
    return {
        "balance": TauBalancing(TauBalancingConfig(v=1.0, max_u=1.0, kf=0.1, km=0.1)),
        "corner": Turn(TurnConfig(v=0.5, max_u=1.0)),
    }


def supervisor(**over: Any) -> Supervisor:
    data: dict[str, Any] = {
        "classify": {**SIDES, "turn_tau_s": 4.0},
        "rules": [{"when": "turn", "use": "corner"}, {"when": "any", "use": "balance"}],
        "dwell_s": 0.0,
    }
    data.update(over)
    return Supervisor(SupervisorConfig.model_validate(data), controllers())


class Body:
    """A yaw axis that follows the command with a first-order lag ``tau_s`` (0: at
    once, the unicycle), and stops turning at once on u = 0 — what the skid-steer
    body measured in docs/control.md does, approximately."""

    def __init__(self, tau_s: float) -> None:
        self.tau_s, self.rate, self.heading = tau_s, 0.0, 0.0

    def step(self, u: float, dt: float) -> None:
        if u == 0.0 or self.tau_s == 0.0:
            self.rate = u
        else:
            self.rate += (u - self.rate) * (1.0 - math.exp(-dt / self.tau_s))
        self.heading += self.rate * dt


def drive(
    sup: Supervisor, script: list[tuple[dict[str, RoiReading], float]], body: Body | None
) -> list[tuple[float, Decision, float]]:
    """Feed readings at FPS for each part; the body's measured yaw rate (if any) goes
    in as Motion. Returns (t, decision, heading) per frame."""
    out, t, dt = [], 0.0, 1.0 / FPS
    for readings, seconds in script:
        for _ in range(round(seconds * FPS)):
            motion = Motion(yaw_rate=body.rate) if body is not None else None
            d = sup.step(t, readings, motion)
            out.append((t, d, body.heading if body is not None else 0.0))  # heading at t
            if body is not None:
                body.step(d.command.u, dt)
            t += dt
    return out


def envs_after(frames: list[tuple[float, Decision, float]], t0: float) -> list[str]:
    seq = [d.env for t, d, _ in frames if t >= t0 and d.command.phase == "act"]
    return [x for i, x in enumerate(seq) if i == 0 or seq[i - 1] != x]


def test_commit_holds_the_turn_until_the_measured_heading_changed() -> None:
    """One corner window, then corridor readings at once (what the slowed-down turn
    law sees, issue 12): the turn goes on until 0.5 rad are measured."""
    body = Body(0.0)
    frames = drive(supervisor(), [(CORRIDOR, 1.3), (CORNER, 0.65), (CORRIDOR, 6.0)], body)
    turning = [(t, h) for t, d, h in frames if d.env == "turn" and d.command.phase == "act"]
    assert turning, "the corner was classified"
    end = max(t for t, _ in turning)
    heading_at_end = next(h for t, _, h in frames if t >= end)
    assert 0.5 - 0.3 <= heading_at_end <= 0.5 + 0.4  # one act turn of slack either way
    assert envs_after(frames, 1.3) == ["turn", "corridor"]


def test_commit_without_a_yaw_measurement_holds_for_min_dwell() -> None:
    frames = drive(supervisor(), [(CORRIDOR, 1.3), (CORNER, 0.65), (CORRIDOR, 6.0)], None)
    turn_t = [t for t, d, _ in frames if d.env == "turn" and d.command.phase == "act"]
    assert 2.0 <= max(turn_t) - min(turn_t) <= 2.0 + 0.65 + 1e-9
    off = drive(
        supervisor(commit={"enabled": False}),
        [(CORRIDOR, 1.3), (CORNER, 0.65), (CORRIDOR, 6.0)],
        None,
    )
    off_t = [t for t, d, _ in off if d.env == "turn" and d.command.phase == "act"]
    assert max(off_t) - min(off_t) < 0.65  # the old behaviour: one act phase


def test_direction_is_chosen_once() -> None:
    """The corner readings flip side mid-turn (the robot has rotated): the committed
    direction does not; every committed act command turns left."""
    flipped = rd(2.7, 2.8, 2.5, 3.1, 3.0)
    frames = drive(supervisor(), [(CORNER, 0.65), (flipped, 1.3)], None)
    us = [d.command.u for _, d, _ in frames if d.env == "turn" and d.command.phase == "act"]
    assert us and all(u >= 0.5 for u in us)


def test_max_heading_ends_a_manoeuvre() -> None:
    """A wall ahead that never goes away (the same readings for 12 s): each committed
    manoeuvre ends once it has measured max_heading_rad (plus at most one act turn)."""
    body = Body(0.0)
    sup = supervisor(commit={"max_heading_rad": 1.0, "min_heading_rad": 0.5})
    starts: dict[float, list[float]] = {}
    t, dt = 0.0, 1.0 / FPS
    for _ in range(round(12.0 * FPS)):
        d = sup.step(t, CORNER, Motion(yaw_rate=body.rate))
        body.step(d.command.u, dt)
        if sup.manoeuvre is not None:
            starts.setdefault(sup.manoeuvre.t0, []).append(body.heading)
        t += dt
    assert len(starts) >= 2
    for headings in starts.values():
        assert max(headings) - min(headings) <= 1.0 + 1.0 * 0.25 + 1e-9


@pytest.mark.parametrize("lag_s", [0.0, 0.8])
def test_heading_act_phases_turn_by_what_was_asked(lag_s: float) -> None:
    """A slow body turns by u x act_s per act phase when act phases last until the
    measured heading change is reached; with fixed act phases it falls far short."""
    per_act = []
    for until in ("heading", "time"):
        body = Body(lag_s)
        sup = supervisor(sense_act={"act_until": until})
        frames = drive(sup, [(CORNER, 0.65 * 4)], body)
        act = [(t, d, h) for t, d, h in frames if d.command.phase == "act"]
        u = act[0][1].command.u
        # heading change over the first act phase (until the next sense frame)
        first_sense = next(t for t, d, _ in frames if t > act[0][0] and d.command.phase == "sense")
        h0 = next(h for t, _, h in frames if t >= act[0][0])
        h1 = next(h for t, _, h in frames if t >= first_sense)
        per_act.append((h1 - h0) / (u * 0.25))
    heading, time = per_act
    assert heading >= 0.75 - 1e-6
    if lag_s == 0.0:
        assert heading == pytest.approx(time)  # a unicycle: the same act phases
    else:
        assert time < 0.5 and heading > 1.5 * time


def test_balancing_act_phases_keep_act_s_on_a_slow_body() -> None:
    """Outside a manoeuvre a small correction is not held on: on the slow body a
    0.1 rad/s correction would need seconds at full speed without a decision."""
    frames = drive(
        supervisor(sense_act={"act_until": "heading"}), [(CORRIDOR, 0.65 * 4)], Body(0.8)
    )
    act = [t for t, d, _ in frames if d.command.phase == "act"]
    assert act and all(d.command.u != 0 for t, d, _ in frames if t in act)
    assert len(act) <= 4 * 4  # at most ceil(act_s x fps) act frames per cycle


def test_heading_tracker_integrates_yaw_rate_or_follows_odometry() -> None:
    h = HeadingTracker()
    for k in range(11):
        h.update(k * 0.1, Motion(yaw_rate=0.5))
    assert h.value == pytest.approx(0.5)
    odo = HeadingTracker()
    for k, yaw in enumerate([3.0, 3.1, -3.1, -3.0]):  # across +-pi
        odo.update(k * 0.1, Motion(heading=yaw))
    assert odo.value == pytest.approx(0.1 + (2 * math.pi - 6.2) + 0.1)
    none = HeadingTracker()
    none.update(0.0, None)
    assert none.value is None


def test_blind_never_creeps_into_what_it_last_saw() -> None:
    """Issue 12: features lost with fl near 1 s. ``slow`` used to creep on at its speed;
    now it stops, and ``recover`` turns in place towards the open side."""
    near = rd(1.0, 1.2, None, 2.0, 2.5)  # left nearer: open to the right
    for action, expected_u in (("slow", 0.0), ("recover", -0.5)):
        sup = supervisor(blind={"action": action, "speed": 0.3}, sense_act={"enabled": False})
        frames = drive(sup, [(near, 0.5), (BLIND, 1.0)], None)
        blind = [d.command for t, d, _ in frames if t >= 0.5]
        assert all(c.law == "blind" and c.v == 0.0 for c in blind)
        assert all(c.u == expected_u for c in blind)


def test_blind_creeps_no_farther_than_the_free_space_it_saw() -> None:
    """Free readings (nearest 3 s at 1 m/s: 3 m) allow 3 - clearance_m metres, less the
    last frame driven at 1 m/s after them, crept at ``speed``; then ``recover`` rotates."""
    sup = supervisor(
        blind={"action": "recover", "speed": 0.5, "clearance_m": 1.0}, sense_act={"enabled": False}
    )
    frames = drive(sup, [(CORRIDOR, 1.0), (BLIND, 8.0)], None)
    blind = [(t, d.command) for t, d, _ in frames if d.env == "blind"]
    crept = sum(c.v for _, c in blind) / FPS
    assert crept == pytest.approx(3.0 - 1.0 - 1.0 / FPS, abs=0.5 / FPS + 1e-9)
    assert blind[-1][1].v == 0.0 and blind[-1][1].u != 0.0


def side_opened(side: str) -> dict[str, RoiReading]:
    """CORRIDOR with the outer ROI of ``side`` looking through an opening (6 s)."""
    fl, fr = (6.0, 3.0) if side == "left" else (3.1, 6.0)
    return rd(fl, 4.7, None, 4.8, fr)


@pytest.mark.parametrize(
    ("opened", "prefer", "expected"),
    [
        (["left"], "right", 1.0),  # an L to the left: the opening wins over prefer
        (["right"], "left", -1.0),
        (["left", "right"], "right", -1.0),  # a T: both ended together, prefer decides
        (["left", "right"], "left", 1.0),
    ],
)
def test_direction_from_the_wall_that_ended(
    opened: list[str], prefer: str, expected: float
) -> None:
    """The corner readings favour neither side; what decides is which outer ROI saw its
    wall end in the seconds before (both within tie_s: a T, ``commit.prefer``)."""
    both = rd(6.0, 4.7, None, 4.8, 6.0)
    view = both if len(opened) == 2 else side_opened(opened[0])
    corner = rd(3.0, 3.0, 2.5, 3.0, 3.0)  # a frontal wall, no side farther
    sup = supervisor(commit={"prefer": prefer})
    frames = drive(sup, [(CORRIDOR, 1.3), (view, 1.3), (corner, 0.65)], None)
    us = [d.command.u for _, d, _ in frames if d.env == "turn" and d.command.phase == "act"]
    assert us and all(u * expected > 0 for u in us)


def test_blind_frame_in_a_sense_lead_turns_a_committed_manoeuvre_in_place() -> None:
    """The discarded lead's blind frames do not stop a law's drive (test_supervisor),
    but a committed manoeuvre's fallback, its turn in place, still applies there:
    driven on through the leads, the unicycle hit the wall of a 135 degree corner
    (every world kind, seed 6108)."""
    lead = round(2.6 * FPS) + 1  # the second frame of the window begun at 2.6 s
    script = [(CORRIDOR, 1.3), (CORNER, (lead - round(1.3 * FPS)) / FPS), (BLIND, 1 / FPS)]
    sup = supervisor(blind={"action": "recover"})
    frames = drive(sup, [*script, (CORNER, 1.0)], Body(0.0))
    t, d, _ = frames[lead]
    assert d.command.phase == "sense" and abs(t - lead / FPS) < 1e-9
    assert all(x.command.law == "corner" for _, x, _ in frames[lead - 8 : lead])
    assert d.command.law == "blind" and d.command.v == 0.0 and d.command.u > 0.0
    assert frames[lead + 1][1].command.u > 0.0  # the turn goes on, in place
