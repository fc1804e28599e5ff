"""The manoeuvre cues read from the walls' plane fits (issue 12, fresh seed 6106): the
closed side of a corner (``direction.along_wall``), a continued turn that would face
into a converging wall (``manoeuvre.converging``), and the turn a wall met at an
angle needs (``manoeuvre.fitted_target``, ``commit.fit_target``)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from core.test_manoeuvre import SIDES, supervisor
from core.test_wallfit import wall_taus

from tauframe.config.settings import Classify, SupervisorConfig
from tauframe.core.direction import along_wall, open_side_rule
from tauframe.core.manoeuvre import Manoeuvre, choose_direction, converging, fitted_target
from tauframe.core.types import RoiReading, WallFit
from tauframe.core.wallfit import fit_wall, fitted_side

CFG = Classify(**SIDES)
#: normalised image x of the paper's five ROIs (the left ones negative)
SPAN = {"fl": (-0.9, -0.5), "l": (-0.45, -0.15), "c": (-0.1, 0.1), "r": (0.15, 0.45),
        "fr": (0.5, 0.9)}  # fmt: skip


def seen(name: str, yaw: float, offset: float, speed: float = 0.5) -> RoiReading:
    """ROI ``name`` reading a wall along the corridor at lateral ``offset`` (left +)
    from a camera yawed ``yaw`` (left +): its median tau and its plane fit."""
    xn = np.linspace(*SPAN[name], 30)
    tau = wall_taus(xn, yaw, offset, speed)
    ok = tau > 0
    fit = fit_wall(xn[ok], tau[ok])
    assert fit is not None
    return RoiReading(name, float(np.median(tau[ok])), int(ok.sum()), fit)


def frontal(name: str, tau: float) -> RoiReading:
    """A wall square to the heading: 1/tau the same across the ROI (bearing ~ 90 deg)."""
    return RoiReading(name, tau, 30, WallFit(1.0 / tau, 0.001))


def empty(name: str) -> RoiReading:
    return RoiReading(name, None, 0, None)


def view(**readings: RoiReading) -> dict[str, RoiReading]:
    return {n: readings.get(n, empty(n)) for n in SPAN}


def test_along_wall_is_the_side_away_from_the_wall_still_along_the_path() -> None:
    # an L to the right: the left outer ROI still sees its wall, the right one the far wall
    left_closed = view(fl=seen("fl", 0.05, 1.5), l=frontal("l", 3.4), r=frontal("r", 3.6),
                       fr=frontal("fr", 3.7))  # fmt: skip
    assert abs(left_closed["fl"].wall.bearing) < 0.1  # type: ignore[union-attr]
    assert along_wall(left_closed, CFG) == -1.0
    right_closed = view(fl=frontal("fl", 3.7), fr=seen("fr", -0.05, -1.5, 1.0))
    assert along_wall(right_closed, CFG) == 1.0
    # both along (a corridor) or neither (a frontal wall, a T): no say
    assert along_wall(view(fl=seen("fl", 0.0, 1.5), fr=seen("fr", 0.0, -1.5)), CFG) is None
    assert along_wall(view(fl=frontal("fl", 3.0), fr=frontal("fr", 3.1)), CFG) is None
    # a wall yawed 0.4 rad off the path is not along it
    assert along_wall(view(fl=seen("fl", 0.4, 1.5), fr=frontal("fr", 3.7)), CFG) is None


def test_choose_direction_along_wall_comes_before_the_yawed_taus() -> None:
    # the frontal wall reads farther on the left (a yaw), but the left wall runs on
    # the inner pair reads 10 % farther on the left (a yaw), the right outer ROI empty
    readings = view(fl=seen("fl", 0.05, 1.5, 1.0), l=frontal("l", 3.95), c=frontal("c", 3.8),
                    r=frontal("r", 3.2))  # fmt: skip
    readings["fl"] = RoiReading("fl", 3.0, 30, readings["fl"].wall)
    base = {"classify": SIDES}
    plain = SupervisorConfig.model_validate(base)
    cued = SupervisorConfig.model_validate({**base, "commit": {"along_wall": True}})
    assert choose_direction(5.0, {}, None, readings, None, plain) == 1.0
    assert choose_direction(5.0, {}, None, readings, None, cued) == -1.0


def test_converging_is_a_wall_on_that_side_running_across_the_way() -> None:
    # yawed 0.6 rad right, 0.8 m from the right wall: it runs across, vanishing left
    at_right = view(l=seen("l", -0.6, -0.8), c=seen("c", -0.6, -0.8), r=seen("r", -0.6, -0.8))
    assert converging(at_right, -1.0)
    assert not converging(at_right, 1.0)
    # the same wall, parallel: not across
    along = view(fr=seen("fr", 0.0, -0.8), r=seen("r", 0.0, -0.8))
    assert not converging(along, -1.0)


def test_converging_is_not_one_fit_against_the_walls_the_others_fit() -> None:
    # a handful of centre features fitted as a left wall across the way, while the
    # right ROIs see their wall vanish to the left: the corridor goes left (suite seed 1)
    c = seen("c", 0.6, 0.8)
    c = RoiReading("c", c.value, 6, c.wall)
    right = {"r": seen("r", -0.2, -1.4), "fr": seen("fr", -0.2, -1.4)}
    assert all(r.wall is not None and r.wall.bearing > 0.1 for r in right.values())
    assert not converging(view(c=c, **right), 1.0)
    assert converging(view(c=c), 1.0)  # alone it is all there is to go by
    # the left wall fitted by more features than the right one: it converges
    left = {n: seen(n, 0.6, 0.8) for n in ("fl", "l", "c")}
    assert converging(view(**left, **right), 1.0)


def test_choose_direction_does_not_continue_into_a_converging_wall() -> None:
    cfg = SupervisorConfig.model_validate({"classify": SIDES, "commit": {"continue_s": 3.0}})
    at_right = view(l=seen("l", -0.6, -0.8), c=seen("c", -0.6, -0.8), r=seen("r", -0.6, -0.8))
    flat = view(fl=frontal("fl", 3.0), l=frontal("l", 3.0), r=frontal("r", 3.0),
                fr=frontal("fr", 3.0))  # fmt: skip
    ended = (4.0, -1.0, 0.6)  # a right turn stopped short 1 s ago
    assert choose_direction(5.0, {}, ended, flat, None, cfg) == -1.0  # carried on
    # L left, skid-steer, seed 6106: carried on, it drove into the right wall
    assert choose_direction(5.0, {}, ended, at_right, None, cfg) == 1.0


def test_fitted_target_is_the_wall_s_bearing_for_a_turn_away_from_it() -> None:
    # yawed 0.3 rad left at the left wall 0.5 m away: a right turn of 0.3 rad
    at_left = view(fl=seen("fl", 0.3, 0.5), l=seen("l", 0.3, 0.5))
    assert fitted_target(at_left, -1.0) == pytest.approx(0.3, abs=0.02)
    assert fitted_target(at_left, 1.0) is None  # towards it: no such target
    assert fitted_target(view(fl=seen("fl", 0.02, 0.5)), -1.0) is None  # run along
    assert fitted_target(view(fl=frontal("fl", 2.0)), -1.0) is None  # a wall ahead


@pytest.mark.parametrize("fit_target", [False, True])
def test_a_manoeuvre_with_a_fitted_target_ends_once_turned_by_it(fit_target: bool) -> None:
    sup = supervisor(commit={"min_heading_rad": 0.5, "exit_windows": 1, "exit_on": "room",
                             "exit_free_m": 1.5, "fit_target": fit_target})  # fmt: skip
    target = 0.3 if fit_target else None
    sup.manoeuvre = Manoeuvre(0.0, 0.0, -1.0, target)
    sup.heading.value, sup._v = -0.35, 0.5
    room = view(fl=seen("fl", 0.0, 1.5), l=frontal("l", 9.0), c=frontal("c", 9.0),
                r=frontal("r", 9.0), fr=seen("fr", 0.0, -1.5))  # fmt: skip
    sup.commit(1.0, "corridor", room, None)
    # turned 0.35 rad: past its 0.3 rad target, short of min_heading_rad
    assert (sup.manoeuvre is None) is fit_target


def test_a_manoeuvre_takes_its_target_where_it_starts() -> None:
    sup = supervisor(commit={"fit_target": True, "near_m": 0.8, "approach_m": None})
    sup.heading.value, sup._v = 0.0, 0.5
    at_left = view(fl=seen("fl", 0.3, 0.5), l=seen("l", 0.3, 0.5), r=frontal("r", 20.0),
                   fr=frontal("fr", 15.0))  # fmt: skip
    sup.commit(1.0, "turn", at_left, None)
    assert sup.manoeuvre is not None
    assert sup.manoeuvre.direction == -1.0  # away from the near left wall
    assert sup.manoeuvre.target == pytest.approx(0.3, abs=0.02)


def oblique(name: str, yaw: float, offset: float, speed: float = 1.0) -> RoiReading:
    """A wall at ``yaw`` to the heading (left +), ``offset`` metres to the side of the
    robot (the camera yawed at a wall is the wall yawed at the camera): the heading
    meets it offset / sin(yaw) ahead."""
    return seen(name, yaw, offset, speed)


def test_crossing_time_is_where_the_heading_meets_a_fitted_wall_across_the_way() -> None:
    from tauframe.core.wallfit import crossing_time

    # a wall 45 degrees across the way, 2 m to the left, at 1 m/s: the heading meets it
    # 2.83 m ahead (the 135 degree corner's oblique wall, seen in fl and l only)
    across = view(fl=oblique("fl", 0.785, 2.0), l=oblique("l", 0.785, 2.0),
                  fr=seen("fr", 0.0, -1.9, 1.0))  # fmt: skip
    assert crossing_time(across) == pytest.approx(2.0 / math.sin(0.785), rel=0.05)
    # one ROI alone is not enough; walls along the path never cross it
    assert crossing_time(view(fl=oblique("fl", 0.785, 2.0))) is None
    along = view(fl=seen("fl", 0.05, 1.9, 1.0), l=seen("l", 0.05, 1.9, 1.0),
                 r=seen("r", 0.05, -1.9, 1.0), fr=seen("fr", 0.05, -1.9, 1.0))  # fmt: skip
    assert crossing_time(along) is None


def test_classify_fit_ahead_turns_on_a_wall_across_the_way_without_the_centre() -> None:
    from tauframe.core.classify import classify

    across = view(fl=oblique("fl", 0.785, 2.0), l=oblique("l", 0.785, 2.0),
                  r=seen("r", 0.0, -1.9, 1.0), fr=seen("fr", 0.0, -1.9, 1.0))  # fmt: skip
    plain = Classify(**SIDES, turn_tau_s=4.0)
    cued = Classify(**SIDES, turn_tau_s=4.0, fit_ahead=True)
    assert classify(across, plain) == "corridor"
    assert classify(across, cued) == "turn"
    far = view(fl=oblique("fl", 0.785, 4.0), l=oblique("l", 0.785, 4.0),
               r=seen("r", 0.0, -1.9, 1.0), fr=seen("fr", 0.0, -1.9, 1.0))  # fmt: skip
    assert classify(far, cued) == "corridor"  # 5.7 s ahead: not yet


def test_a_near_turn_avoids_the_near_wall_whatever_the_far_wall_runs_along() -> None:
    # an off-centre start yawed 0.3 rad at its left wall 0.4 m away: the right wall runs
    # along the path, and along_wall alone would turn left, into the near wall
    start = view(fl=seen("fl", 0.3, 0.4), l=seen("l", 0.3, 0.4), r=seen("r", 0.0, -2.5),
                 fr=seen("fr", 0.0, -2.5))  # fmt: skip
    cfg = SupervisorConfig.model_validate({"classify": SIDES, "commit": {"along_wall": True}})
    assert choose_direction(0.4, {}, None, start, None, cfg) == 1.0
    assert choose_direction(0.4, {}, None, start, None, cfg, avoid=True) == -1.0
    sup = supervisor(commit={"along_wall": True, "near_m": 0.8, "approach_m": None})
    sup.heading.value, sup._v = 0.0, 0.5
    assert sup.decide(0.4, start, "act").env == "turn"  # l within near_m
    assert sup.manoeuvre is not None and sup.manoeuvre.direction == -1.0


def test_a_turn_with_the_wall_ahead_within_the_approach_avoids_it() -> None:
    # a start yawed at its near left wall, the centre within turn_tau_s (classed "turn"
    # by it, not by near_m): 0.85 m of room, less than an approach ends at
    start = view(l=seen("l", 0.3, 0.4), c=frontal("c", 2.5), r=seen("r", 0.0, -2.5),
                 fr=seen("fr", 0.0, -2.5))  # fmt: skip
    sup = supervisor(classify={**SIDES, "turn_tau_s": 4.0},
                     commit={"along_wall": True, "near_m": 0.5, "approach_m": 2.0})  # fmt: skip
    sup.heading.value, sup._v = 0.0, 0.5
    assert sup.decide(0.4, start, "act").env == "turn"
    assert sup.approach.direction == -1.0  # away from the near left wall


def test_open_side_a_seen_side_farther_than_ahead_wins_over_its_wall_fit() -> None:
    # started 1 m off centre in a 3 m corridor, yawed 0.3 rad at the left wall, which
    # shows no features that near: the centre reads that wall about 1.6 m ahead (3.1 s
    # at 0.5 m/s, no fit of its own), the right ROIs their own wall 2.5 m away, farther
    start = view(c=RoiReading("c", 3.1, 30, None), r=seen("r", 0.3, -2.5),
                 fr=seen("fr", 0.3, -2.5))  # fmt: skip
    assert fitted_side(start, -1.0) == -1.0  # the fit finds the right wall...
    assert open_side_rule(start, CFG, None) == (-1.0, "one_side_farther")  # ...not the way
    # into an L to the left, its wall ahead 3 m away (6 s): the right wall, seen 2.7 m
    # ahead, reads nearer than that (it ends at the wall ahead, so it always does), and
    # the fit decides
    l_left = view(c=frontal("c", 6.0), r=frontal("r", 6.0), fr=seen("fr", 0.0, -1.9))
    assert open_side_rule(l_left, CFG, None) == (1.0, "one_side_fit")
