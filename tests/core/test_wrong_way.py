"""Corners taken the wrong way (issue 12, fresh seeds 5000-5001): the direction chosen
from a near-tie of the inner ROIs, which look at the wall ahead, and the blind
rotation that then carried a wrong turn on into the corridor already driven."""

from __future__ import annotations

import math

import pytest
from core.test_manoeuvre import BLIND, FPS, SIDES, Body, rd, supervisor

from tauframe.config.settings import Classify, SupervisorConfig
from tauframe.core.blind import BlindFallback
from tauframe.core.direction import open_side, open_side_rule, pair_sums, sharp_corner
from tauframe.core.manoeuvre import YawResponse, bend
from tauframe.core.types import Command, Motion

CFG = Classify.model_validate({**SIDES})


def test_open_side_outer_pair_decides_over_a_yawed_inner_pair() -> None:
    # an L to the left, yawed right: the inner pair (the wall ahead) reads the right
    # farther, the outer pair sees the right wall and, on the left, the opening
    yawed_l = rd(3.9, 3.6, 3.6, 4.1, 3.5)
    assert open_side(yawed_l, CFG, None) == 1.0
    # the pairs together lean right (-0.1): what the choice followed before
    score, total = pair_sums(yawed_l, CFG)
    assert score == pytest.approx(-0.1) and total == pytest.approx(15.1)
    # an outer pair within 5 % says nothing: the pairs together decide, as before
    assert open_side(rd(3.0, 3.5, 3.6, 4.2, 3.1), CFG, None) == -1.0
    assert open_side(rd(3.1, 4.2, 3.6, 3.5, 3.0), CFG, None) == 1.0


def test_open_side_without_a_mirrored_pair_turns_away_from_the_nearer_side() -> None:
    # skid-steer, realistic walls: l near (the left wall 0.75 m away), fr far
    view = rd(None, 1.85, 3.6, None, 5.6)
    assert open_side(view, CFG, None) == -1.0
    assert open_side(rd(5.6, None, 3.6, 1.85, None), CFG, None) == 1.0
    # within 1.5 x of each other: not evidence enough; prefer decides
    assert open_side(rd(None, 3.0, 3.6, None, 4.0), CFG, None, prefer="left") == 1.0
    assert open_side(rd(None, 3.0, 3.6, None, 4.0), CFG, None, prefer="right") == -1.0


def test_open_side_turns_to_an_empty_outer_roi_when_the_taus_tie() -> None:
    # an S's second corner (skid-steer, bernoulli, seed 6104): a flat view 0.2 % apart,
    # fr empty (the right wall ended); the tie-break of the taus chose left
    view = rd(6.574, 6.603, 6.85, 6.572, None)
    assert pair_sums(view, CFG)[0] > 0  # what decided before: left
    assert open_side(view, CFG, None) == -1.0
    assert open_side(rd(None, 6.572, 6.85, 6.603, 6.574), CFG, None) == 1.0
    # the taus still decide first when they differ
    assert open_side(rd(7.5, 7.6, 6.85, 6.5, None), CFG, None) == 1.0
    # an inner pair incomplete: no such evidence (prefer decides the tie below)
    assert open_side(rd(None, 3.0, 3.6, None, 4.0), CFG, None, prefer="right") == -1.0


def test_sharp_corner_turns_towards_the_nearer_side() -> None:
    # a 135 degree L to the left (issue 12, seed 4000): the outer wall comes back on the
    # left, so the left reads nearer; both outer ROIs see near walls
    sharp_l = rd(1.71, 2.45, 3.32, 3.59, 1.75)
    assert sharp_corner(sharp_l, CFG) == 1.0 and open_side(sharp_l, CFG, None) == 1.0
    assert pair_sums(sharp_l, CFG)[0] < 0  # "towards the larger taus": right, the wrong way
    sharp_r = rd(1.75, 3.59, 3.32, 2.45, 1.71)
    assert sharp_corner(sharp_r, CFG) == -1.0 and open_side(sharp_r, CFG, None) == -1.0


@pytest.mark.parametrize(
    "taus",
    [
        (3.83, 4.12, 3.95, 2.7, 1.62),  # 90 degrees: the open side's outer ROI sees far
        (3.97, 6.24, 3.98, 3.83, 2.97),  # 45 degrees: the open side's inner sees the new leg
        (3.7, 3.8, 3.8, 3.9, 3.9),  # a frontal wall, barely yawed: no slope
        (1.7, 2.4, None, 3.6, 1.8),  # no centre reading: no shape to read
    ],
)
def test_sharp_corner_leaves_other_corners_to_the_other_rules(
    taus: tuple[float | None, ...],
) -> None:
    assert sharp_corner(rd(*taus), CFG) is None


def blind_fallback(limit: float | None) -> BlindFallback:
    cfg = SupervisorConfig.model_validate(
        {
            "classify": {**SIDES},
            "rules": [{"when": "any", "use": "balance"}],
            "blind": {"action": "recover", "rotate_u": 0.5, "max_turn_rad": limit},
        }
    )
    fb = BlindFallback(cfg)
    fb.came_along = 0.0
    return fb


@pytest.mark.parametrize("limit", [2.5, None])
def test_blind_rotation_reverses_at_max_turn_from_the_way_it_came(limit: float | None) -> None:
    """A right turn taken at a left L ended at -1.4 rad, blind: the recovery rotates on
    to the right. Bounded, it turns back at -2.5 rad and sweeps to the left, where the
    L opens; unbounded it ends facing back down the corridor (-pi)."""
    fb = blind_fallback(limit)
    heading, t, dt = -1.4, 0.0, 1.0 / FPS
    headings = []
    while t < 12.0:
        cmd = fb.command(
            t,
            "act",
            BLIND,
            heading=heading,
            last_seen=None,
            turning=None,
            turned_to=-1.0,
            room_m=0.0,
        )
        assert cmd.v == 0.0
        heading += cmd.u * dt
        headings.append(heading)
        t += dt
    if limit is None:
        assert min(headings) < -math.pi
    else:
        assert min(headings) == pytest.approx(-limit, abs=0.05)
        assert headings[-1] > 0.0  # swept back through the way it came, to the left


def test_blind_rotation_measures_a_view_at_the_bound_before_turning_back() -> None:
    """A 135 degree corner turned the right way went blind 1.9 rad into it; its new leg
    came into view (features, no tau yet: turning in place) at the bound, 0.7 rad into
    the rotation, short of ``rotate_rad``: the rotation turned back to the wall beside
    it. At the bound a view with features is measured first, once."""
    from tauframe.core.types import RoiReading

    fb = blind_fallback(2.5)
    view = {n: RoiReading(n, None, 40) for n in ("fl", "l", "c", "r", "fr")}

    def at(t: float, heading: float, readings: object) -> Command:
        return fb.command(
            t, "act", readings, heading=heading, last_seen=None, turning=None,  # type: ignore[arg-type]
            turned_to=1.0, room_m=0.0,
        )  # fmt: skip

    assert at(0.0, 1.9, BLIND).u > 0.0  # rotating on to the left
    assert at(0.5, 2.3, BLIND).u > 0.0  # 0.4 rad into it: on
    probe = at(1.0, 2.51, view)  # at the bound with a view: creep to measure it
    assert probe.v > 0.0 and probe.u == 0.0
    # the probe goes on at the bound; measured to clearance_m and still blind, it turns
    # back, and does not probe at the bound again
    b = fb.config.blind
    frames = round((b.clearance_m / b.speed + 1.0) * FPS)
    after = [at(1.0 + k / FPS, 2.51, view) for k in range(1, frames)]
    assert after[-1].v == 0.0 and after[-1].u < 0.0
    crept = sum(c.v for c in after) / FPS
    assert crept == pytest.approx(b.clearance_m, abs=b.speed / FPS * 2)  # no farther


def test_supervisor_came_along_is_the_heading_at_the_last_manoeuvre() -> None:
    sup = supervisor(sense_act={"enabled": False}, blind={"action": "recover", "max_turn_rad": 2.5})
    body = Body(0.0)
    body.heading = 0.0
    t = 0.0
    for readings, seconds in (
        (rd(3.1, 4.7, None, 4.8, 3.0), 1.0),
        (rd(3.0, 3.1, 2.5, 2.8, 2.7), 1.0),
    ):
        for _ in range(round(seconds * FPS)):
            d = sup.step(t, readings, Motion(yaw_rate=body.rate))
            body.step(d.command.u, 1.0 / FPS)
            t += 1.0 / FPS
    assert sup.manoeuvre is not None and sup.blind.course is not None
    assert sup.blind.came_along == pytest.approx(sup.blind.course)
    assert abs(sup.blind.came_along) < 0.2  # before the turn


def test_blind_course_is_the_heading_without_the_corridor_laws_swing() -> None:
    """The corridor law swings the heading about the corridor's direction; the blind
    rotation's bound is measured from their mean, not from wherever the swing was when
    the manoeuvre began (0.2 rad off: the bound fell 0.1 rad short of a 135 degree
    corner's new leg, seed 6102)."""
    fb = blind_fallback(2.5)
    for k in range(150):  # 10 s at 15 Hz, +-0.2 rad about 0.05 with a 1.3 s period
        fb.track(0.05 + 0.2 * math.sin(2 * math.pi * k / 20), 1.0 / FPS)
    fb.track(-0.2, 1.0 / FPS)  # where the swing is when the corner is classified
    assert fb.course == pytest.approx(0.05, abs=0.06)
    fb.track(None, 1.0 / FPS)  # nothing measured: unchanged
    assert fb.course == pytest.approx(0.05, abs=0.06)


def test_yaw_response_measures_the_fraction_of_the_commanded_turn() -> None:
    resp = YawResponse(horizon_rad=1.5, min_rad=0.3)
    assert resp.ratio is None
    for _ in range(30):  # 2 s at u = 1 rad/s, the body turning at a quarter of that
        resp.update(1.0, 1.0 / FPS, 0.25 / FPS)
    assert resp.ratio == pytest.approx(0.25)
    for _ in range(30):  # straight: nothing commanded, nothing learnt
        resp.update(0.0, 1.0 / FPS, 0.0)
    assert resp.ratio == pytest.approx(0.25)
    for _ in range(60):  # now it delivers the full rate (right turns): the old is forgotten
        resp.update(-1.0, 1.0 / FPS, -1.0 / FPS)
    assert resp.ratio is not None and resp.ratio > 0.9


def test_bend_match_radius_scales_the_committed_speed_by_the_response() -> None:
    cfg = supervisor(commit={"speed": 0.3, "min_u": 1.0, "match_radius": 0.2}).config
    cmd = Command(0.5, 0.4, "corner", "act")
    view = rd(3.0, 3.1, 2.5, 2.8, 2.7)
    assert bend(cmd, view, 1.0, cfg, 1.0, None).v == pytest.approx(0.3)  # not measured yet
    slow = bend(cmd, view, 1.0, cfg, 1.0, 0.25)
    assert slow.v == pytest.approx(0.075) and slow.u == 1.0  # v / u_delivered = 0.3 m
    assert bend(cmd, view, 1.0, cfg, 1.0, 0.05).v == pytest.approx(0.06)  # the floor, 0.2
    off = supervisor(commit={"speed": 0.3, "min_u": 1.0}).config
    assert bend(cmd, view, 1.0, off, 1.0, 0.25).v == pytest.approx(0.3)


def test_supervisor_slows_a_committed_turn_on_a_body_that_slips() -> None:
    """Closed loop on scripted readings: a body that delivers a quarter of the commanded
    rate (the skid-steer at 0.3 m/s) gets committed act phases at a quarter of
    commit.speed once that has been measured; a unicycle keeps commit.speed."""

    def act_speeds(slip: float) -> list[float]:
        sup = supervisor(
            sense_act={"enabled": True, "sense_s": 0.4, "act_s": 0.25},
            commit={"speed": 0.3, "min_u": 1.0, "match_radius": 0.2, "max_heading_rad": 3.0},
        )
        heading, t, out = 0.0, 0.0, []
        for _ in range(round(6.0 * FPS)):
            d = sup.step(t, rd(3.0, 3.1, 2.5, 2.8, 2.7), Motion(heading=heading))
            if d.command.phase == "act" and sup.manoeuvre is not None:
                out.append(d.command.v)
            heading += slip * d.command.u / FPS
            t += 1.0 / FPS
        return out

    skid, unicycle = act_speeds(0.25), act_speeds(1.0)
    assert skid and unicycle
    assert skid[-1] == pytest.approx(0.075, abs=0.01)
    assert min(unicycle) == pytest.approx(0.3)


def test_choose_direction_sharp_corner_overrides_two_openings_apart() -> None:
    """Two sides "opened" 3 s apart (not a T): the latest one chose the way, the wrong
    one at a 135 degree corner (seed 6101); the corner's shape decides first."""
    from tauframe.core.manoeuvre import choose_direction

    cfg = SupervisorConfig.model_validate({"classify": {**SIDES}})
    opened = {"left": 3.7, "right": 6.9}
    sharp_l = rd(1.94, 2.35, 3.52, 4.74, 2.27)
    assert choose_direction(9.5, opened, None, sharp_l, None, cfg) == 1.0
    # without the shape (an ordinary view) the latest opening still decides
    plain = rd(3.1, 4.7, None, 4.8, 3.0)
    assert choose_direction(9.5, opened, None, plain, None, cfg) == -1.0
    # one opening alone is not overridden: it is right at 94 % (replayed decisions)
    assert choose_direction(9.5, {"right": 6.9}, None, sharp_l, None, cfg) == -1.0


def test_open_side_rule_names_the_rule_that_chose() -> None:
    # the same views as above, now with the rule each answer came from
    assert open_side_rule(rd(3.9, 3.6, 3.6, 4.1, 3.5), CFG, None) == (1.0, "outer_pair")
    assert open_side_rule(rd(3.0, 3.5, 3.6, 4.2, 3.1), CFG, None) == (-1.0, "pair_sums")
    assert open_side_rule(rd(None, 1.85, 3.6, None, 5.6), CFG, None) == (-1.0, "nearer_side")
    view = rd(None, 3.0, 3.6, None, 4.0)
    assert open_side_rule(view, CFG, None, prefer="right") == (-1.0, "prefer")
    # the direction is open_side's, whatever the rule
    for taus in (
        (3.9, 3.6, 3.6, 4.1, 3.5),
        (None, 1.85, 3.6, None, 5.6),
        (5.6, None, 3.6, 1.85, None),
    ):
        assert open_side_rule(rd(*taus), CFG, None)[0] == open_side(rd(*taus), CFG, None)


def test_sharp_corner_partial_reads_without_the_centre_or_the_far_outer() -> None:
    partial = Classify.model_validate({**SIDES, "sharp_partial": True})
    no_centre = rd(1.7, 2.4, None, 3.6, 1.8)  # the 135 degree view, the wall ahead bare
    no_far_outer = rd(1.71, 2.45, 3.32, 3.59, None)
    for view in (no_centre, no_far_outer):
        assert sharp_corner(view, CFG) is None  # the default needs every ROI
        assert sharp_corner(view, partial) == 1.0
    # mirrored
    assert sharp_corner(rd(1.8, 3.6, None, 2.4, 1.7), partial) == -1.0
    # without the centre, a far inner ROI more than 1.8 x the near one looks down a
    # new leg (45 degrees), not at a sloping wall: no sharp corner
    assert sharp_corner(rd(1.7, 2.4, None, 4.5, 1.8), partial) is None
    # a 90 degree corner's view stays silent with the setting too
    assert sharp_corner(rd(3.83, 4.12, 3.95, 2.7, 1.62), partial) is None
    # the near side's outer ROI is always needed
    assert sharp_corner(rd(None, 2.4, 3.3, 3.6, 1.8), partial) is None
