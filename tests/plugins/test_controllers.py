"""Steering laws: signs from corridor geometry, config forms, missing readings, state.

Readings come from :func:`tauframe.analysis.theory.wall_tau` for a robot at a known offset and
heading in a corridor, seen through the paper's five ROIs of a 640 px, 70 degree
camera, so "left of centre turns right" is checked against geometry, not against
numbers typed to make it pass.
"""

from __future__ import annotations

import math
from typing import Any

import pytest
import yaml
from pydantic import ValidationError
from tauframe.plugins.controllers.single_wall import SingleWall, SingleWallConfig
from tauframe.plugins.controllers.tau_balancing import TauBalancing, TauBalancingConfig
from tauframe.plugins.controllers.turn import (
    TauDifference,
    TauDifferenceConfig,
    Turn,
    TurnConfig,
)
from tauframe.plugins.rois.paper5 import Paper5, Paper5Config

from tauframe.analysis import theory
from tauframe.config.model import dump, validate
from tauframe.core.types import CameraModel, ControlState, RoiReading
from tauframe.extend.registry import Registry

CAM = CameraModel.from_hfov(640, 480, math.radians(70.0))
ANGLES = {
    r.name: theory.viewing_angle((r.x0 + r.x1) / 2, CAM)
    for r in Paper5(Paper5Config()).regions(640, 480)
}
R, V = 1.0, 0.5
ACT = ControlState(t=0.0, phase="act", extras={"selected_at": 0.0})


def corridor(y: float, theta: float = 0.0, half_width: float = R) -> dict[str, RoiReading]:
    """Readings of a robot at offset y (+ left) and heading theta (+ left)."""
    out = {}
    for name, a in ANGLES.items():
        tau = theory.wall_tau(a, y, theta, half_width, V)
        ok = math.isfinite(tau)
        out[name] = RoiReading(name, tau if ok else None, 50 if ok else 0)
    return out


def reading(value: float | None, name: str = "x") -> RoiReading:
    return RoiReading(name, value, 0 if value is None else 40)


# --- tau balancing -------------------------------------------------------------------------


def test_tau_balancing_left_of_centre_turns_right() -> None:
    law = TauBalancing(TauBalancingConfig())
    assert law.command(corridor(0.3), ACT).u < 0
    assert law.command(corridor(-0.3), ACT).u > 0
    assert law.command(corridor(0.0), ACT).u == pytest.approx(0.0, abs=1e-12)


def test_tau_balancing_heading_towards_left_wall_turns_right() -> None:
    law = TauBalancing(TauBalancingConfig())
    assert law.command(corridor(0.0, 0.1), ACT).u < 0
    assert law.command(corridor(0.0, -0.1), ACT).u > 0


def test_tau_balancing_shorthand_is_the_paper_law() -> None:
    readings = corridor(0.2, 0.05)
    tau = {n: r.value for n, r in readings.items()}
    expected = 0.2 * (tau["fl"] - tau["fr"]) + 0.1 * (tau["l"] - tau["r"])  # type: ignore[operator]
    cmd = TauBalancing(TauBalancingConfig(kf=0.2, km=0.1, max_u=100.0)).command(readings, ACT)
    assert cmd.u == pytest.approx(expected)
    assert (cmd.v, cmd.law, cmd.phase) == (0.5, "tau_balancing", "act")


def test_tau_balancing_two_roi_layout_with_pairs() -> None:
    cfg = TauBalancingConfig(pairs=[{"left": "L", "right": "R", "k": 0.5}])  # type: ignore[list-item]
    law = TauBalancing(cfg)
    assert law.rois() == {"L", "R"}
    cmd = law.command({"L": reading(2.0, "L"), "R": reading(3.0, "R")}, ACT)
    assert cmd.u == pytest.approx(-0.5)


def test_tau_balancing_zero_gain_drops_the_pair_and_its_rois() -> None:
    law = TauBalancing(TauBalancingConfig(far=("a", "b"), km=0.0))
    assert law.rois() == {"a", "b"}


def test_tau_balancing_rejects_pairs_mixed_with_shorthand() -> None:
    with pytest.raises(ValidationError, match="give either pairs or kf, not both"):
        TauBalancingConfig(pairs=[{"left": "a", "right": "b", "k": 1.0}], kf=0.3)  # type: ignore[list-item]


def test_tau_balancing_rejects_a_law_without_pairs() -> None:
    with pytest.raises(ValidationError, match="no ROI pair with a nonzero gain"):
        TauBalancingConfig(kf=0.0, km=0.0)


def test_tau_balancing_skips_pairs_with_missing_or_nonfinite_readings() -> None:
    law = TauBalancing(TauBalancingConfig(kf=0.2, km=0.1, max_u=10.0))
    readings = {
        "fl": reading(None, "fl"),
        "fr": reading(1.0, "fr"),
        "l": reading(5.0, "l"),
        "r": reading(3.0, "r"),
    }
    assert law.command(readings, ACT).u == pytest.approx(0.1 * 2.0)
    readings["l"] = reading(math.nan, "l")
    assert law.command(readings, ACT).u == 0.0
    readings["l"] = reading(math.inf, "l")
    assert law.command(readings, ACT).u == 0.0


def test_tau_balancing_saturates_at_max_u() -> None:
    law = TauBalancing(TauBalancingConfig(max_u=0.4))
    readings = {n: reading(v, n) for n, v in {"fl": 50.0, "fr": 1.0, "l": 1, "r": 1}.items()}
    assert law.command(readings, ACT).u == 0.4
    readings = {n: reading(v, n) for n, v in {"fl": 1.0, "fr": 50.0, "l": 1, "r": 1}.items()}
    assert law.command(readings, ACT).u == -0.4


def test_tau_balancing_config_round_trips_through_dump(registry: Registry) -> None:
    for controller in (
        {"type": "tau_balancing", "kf": 0.3},
        {"type": "tau_balancing", "pairs": [{"left": "fl", "right": "fr", "k": 0.2}]},
    ):
        data = {"platform": {"type": "synthetic"}, "controllers": {"b": controller}}
        config: Any = validate(data, registry, "t.yaml")
        again: Any = validate(yaml.safe_load(dump(config)), registry, "t.yaml")
        assert again.controllers["b"] == config.controllers["b"]


# --- single wall -----------------------------------------------------------------------------


def wall_only(y: float, side: str, theta: float = 0.0) -> dict[str, RoiReading]:
    """Only one wall: the other side's ROIs see nothing."""
    out = corridor(y, theta)
    gone = ("fr", "r") if side == "left" else ("fl", "l")
    return {n: (reading(None, n) if n in gone else r) for n, r in out.items()}


@pytest.mark.parametrize("side,roi", [("left", "fl"), ("right", "fr")])
def test_single_wall_too_close_turns_away(side: str, roi: str) -> None:
    c = 1.5
    law = SingleWall(SingleWallConfig(roi=roi, side=side, k=1.0, c=c, v=V, max_u=5.0))
    y_rest = theory.single_wall_rest(c, ANGLES[roi], R, V, side)
    towards = 1.0 if side == "left" else -1.0
    near = law.command(wall_only(y_rest + 0.1 * towards, side), ACT).u
    far = law.command(wall_only(y_rest - 0.1 * towards, side), ACT).u
    rest = law.command(wall_only(y_rest, side), ACT).u
    assert near * towards < 0  # too close: turn away from the wall
    assert far * towards > 0
    assert rest == pytest.approx(0.0, abs=1e-9)


def test_single_wall_law_value() -> None:
    law = SingleWall(SingleWallConfig(roi="r", side="right", k=2.0, c=1.0, max_u=10.0))
    assert law.command({"r": reading(1.25, "r")}, ACT).u == pytest.approx(-0.5)
    assert law.rois() == {"r"}


def test_single_wall_auto_c_from_first_act_reading_not_sense() -> None:
    law = SingleWall(SingleWallConfig(roi="fl", side="left", c="auto", k=1.0))
    sense = ControlState(t=0.0, phase="sense", extras={"selected_at": 0.0})
    assert law.command({"fl": reading(3.0, "fl")}, sense).u == 0.0
    assert law.c is None  # a dry run does not take the set point
    assert law.command({"fl": reading(2.0, "fl")}, ACT).u == 0.0
    assert law.c == 2.0
    assert law.command({"fl": reading(1.5, "fl")}, ACT).u == pytest.approx(-0.5)
    # switched back in later: a fresh set point
    again = ControlState(t=5.0, phase="act", extras={"selected_at": 5.0})
    assert law.command({"fl": reading(1.5, "fl")}, again).u == 0.0
    assert law.c == 1.5


def test_single_wall_missing_reading_goes_straight() -> None:
    law = SingleWall(SingleWallConfig(roi="fl", side="left", c=1.0))
    cmd = law.command({"fl": reading(None, "fl")}, ACT)
    assert (cmd.u, cmd.v) == (0.0, 0.5)


@pytest.mark.parametrize("side,roi,inner", [("left", "fl", "l"), ("right", "fr", "r")])
def test_single_wall_fallback_holds_the_same_wall_on_the_inner_roi(
    side: str, roi: str, inner: str
) -> None:
    c = 1.5
    law = SingleWall(
        SingleWallConfig(roi=roi, side=side, k=1.0, c=c, v=V, max_u=5.0, fallback=inner)
    )
    assert law.rois() == {roi, inner}
    y_rest = theory.single_wall_rest(c, ANGLES[roi], R, V, side)
    towards = 1.0 if side == "left" else -1.0

    def without_outer(y: float) -> dict[str, RoiReading]:
        return {**wall_only(y, side), roi: reading(None, roi)}

    near = law.command(without_outer(y_rest + 0.1 * towards), ACT).u
    far = law.command(without_outer(y_rest - 0.1 * towards), ACT).u
    assert near * towards < 0 and far * towards > 0  # as on the outer ROI
    # at the outer ROI's rest distance the scaled inner tau is within 1 % of c
    assert law.command(without_outer(y_rest), ACT).u == pytest.approx(0.0, abs=0.015)
    # no fallback: straight on, as before
    plain = SingleWall(SingleWallConfig(roi=roi, side=side, k=1.0, c=c, v=V, max_u=5.0))
    assert plain.command(without_outer(y_rest + 0.1 * towards), ACT).u == 0.0


def test_single_wall_rejects_nonpositive_c() -> None:
    with pytest.raises(ValidationError, match="c must be a tau > 0 s or 'auto'"):
        SingleWallConfig(c=-1.0)


# --- turn --------------------------------------------------------------------------------------


def test_turn_turns_towards_the_open_side_at_reduced_speed() -> None:
    law = Turn(TurnConfig())
    # an L corner opening to the left: no features left, the right wall close
    readings = {
        "fl": reading(None, "fl"),
        "l": reading(None, "l"),
        "r": reading(2.0, "r"),
        "fr": reading(1.0, "fr"),
    }
    cmd = law.command(readings, ACT)
    assert cmd.u == 1.0  # saturated, to the left
    assert cmd.v == 0.25 < TauBalancingConfig().v
    mirrored = {"fl": readings["fr"], "l": readings["r"], "r": readings["l"], "fr": readings["fl"]}
    assert law.command(mirrored, ACT).u == -1.0


def test_turn_balanced_view_still_turns_to_the_larger_side() -> None:
    law = Turn(TurnConfig(min_u=0.3))
    readings = {
        "fl": reading(1.02, "fl"),
        "fr": reading(1.0, "fr"),
        "l": reading(2.0, "l"),
        "r": reading(2.0, "r"),
    }
    assert law.command(readings, ACT).u == pytest.approx(0.3)
    tie = {**readings, "fl": reading(1.0, "fl")}
    assert law.command(tie, ACT).u == pytest.approx(0.3)
    assert Turn(TurnConfig(prefer="right")).command(tie, ACT).u == pytest.approx(-0.3)


def test_turn_with_no_readings_goes_straight() -> None:
    cmd = Turn(TurnConfig()).command({n: reading(None, n) for n in ANGLES}, ACT)
    assert cmd.u == 0.0


# --- tau difference (experimental) ---------------------------------------------------------------


def test_tau_difference_heading_towards_left_wall_turns_right() -> None:
    law = TauDifference(TauDifferenceConfig(left="fl", right="fr", k=1.0, v=V))
    theta, t1 = 0.1, 0.65
    before = corridor(0.0, theta)
    y1 = V * t1 * math.sin(theta)  # drove straight towards the left wall
    after = corridor(y1, theta)
    assert law.command(before, ACT).u == 0.0  # nothing to difference yet
    cmd = law.command(after, ControlState(t=t1, phase="act", extras={"selected_at": 0.0}))
    slope_l = (after["fl"].value - before["fl"].value) / (t1 * V)  # type: ignore[operator]
    slope_r = (after["fr"].value - before["fr"].value) / (t1 * V)  # type: ignore[operator]
    assert slope_l < 0 < slope_r
    assert cmd.u == pytest.approx(max(-1.0, slope_l - slope_r))
    assert cmd.u < 0


def test_tau_difference_ignores_sense_calls_and_close_samples() -> None:
    law = TauDifference(TauDifferenceConfig(min_dt=0.2, max_u=50.0))
    a = {"fl": reading(2.0, "fl"), "fr": reading(2.0, "fr")}
    b = {"fl": reading(1.0, "fl"), "fr": reading(3.0, "fr")}
    law.command(a, ACT)
    assert law.command(b, ControlState(t=0.1, phase="act", extras={"selected_at": 0.0})).u == 0.0
    sense = ControlState(t=0.3, phase="sense", extras={"selected_at": 0.0})
    assert law.command(b, sense).u == 0.0
    cmd = law.command(b, ControlState(t=0.5, phase="act", extras={"selected_at": 0.0}))
    assert cmd.u == pytest.approx((-1.0 - 1.0) / (0.5 * 0.5))


@pytest.mark.parametrize(("side", "sign"), [("left", 1.0), ("right", -1.0)])
def test_single_wall_plane_tau_sets_a_distance_not_a_heading(side: str, sign: float) -> None:
    from tauframe.core.types import WallFit

    # 0.6 m from the wall at 1 m/s, yawed 0.3 rad at it; the ROI at |x| = 0.7
    d, yaw, x = 0.6, 0.3, 0.7
    wall = WallFit(a=math.sin(yaw) / d, b=-sign * math.cos(yaw) / d)
    value = 1.0 / (wall.a + wall.b * (-sign * x))  # what the ROI reads
    parallel = d / x
    law = SingleWall(
        SingleWallConfig(roi="fl", side=side, c="auto", k=1.0, tau_from="plane", max_u=5.0)
    )
    assert law.tau({"fl": RoiReading("fl", value, 40, wall)}) == pytest.approx(parallel)
    law.command({"fl": RoiReading("fl", value, 40, wall)}, ACT)
    assert law.c == pytest.approx(parallel)  # the set point is the distance alone
    # later, parallel at the same distance: the reading law would turn back towards
    # the wall (its c was the yawed, nearer value); this one holds still
    flat = WallFit(a=0.0, b=-sign / d)
    later = ControlState(t=1.0, phase="act", extras={"selected_at": 0.0})
    assert law.command({"fl": RoiReading("fl", parallel, 40, flat)}, later).u == pytest.approx(
        0.0, abs=1e-9
    )
    reading_law = SingleWall(SingleWallConfig(roi="fl", side=side, c="auto", k=1.0, max_u=5.0))
    reading_law.command({"fl": RoiReading("fl", value, 40, wall)}, ACT)
    u = reading_law.command({"fl": RoiReading("fl", parallel, 40, flat)}, later).u
    assert sign * u > 0.2  # towards the wall
    # a fit of the other side's wall leaves the value as read
    other = WallFit(a=wall.a, b=-wall.b)
    assert law.tau({"fl": RoiReading("fl", value, 40, other)}) == pytest.approx(value)


def corridor_view(y: float, theta: float) -> dict[str, RoiReading]:
    """The model's readings and plane fits of paper-like ROIs, 1.5 m half-width, 1 m/s."""
    angles = {"fl": 0.62, "l": 0.31, "r": -0.31, "fr": -0.62}
    out = {}
    for name, a in angles.items():
        tau = theory.roi_tau([a], y, theta, 1.5, 1.0)
        out[name] = RoiReading(name, tau, 40, theory.roi_wall([a], y, theta, 1.5, 1.0))
    return out


def test_tau_balancing_plane_tau_balances_the_offset_not_the_heading() -> None:
    plane = TauBalancing(TauBalancingConfig(v=1.0, kf=0.2, km=0.2, tau_from="plane", max_u=9.0))
    plain = TauBalancing(TauBalancingConfig(v=1.0, kf=0.2, km=0.2, max_u=9.0))
    centred, yawed = corridor_view(0.0, 0.0), corridor_view(0.0, 0.2)
    assert plane.command(centred, ACT).u == pytest.approx(0.0, abs=1e-9)
    # centred but yawed left: the plain law's taus see it (turns right); the plane
    # law's pairs see the centred offset alone
    assert plain.command(yawed, ACT).u < -0.3
    assert plane.command(yawed, ACT).u == pytest.approx(0.0, abs=1e-9)
    # 0.5 m left of centre: away from the left wall, the same with or without a yaw
    off = plane.command(corridor_view(0.5, 0.0), ACT).u
    assert off < -0.3
    assert plane.command(corridor_view(0.5, 0.2), ACT).u == pytest.approx(off, rel=1e-6)
    # align_k turns it parallel: -align_k x the yaw (the walls vanish 0.2 rad right)
    align = TauBalancing(
        TauBalancingConfig(v=1.0, kf=0.2, km=0.2, tau_from="plane", align_k=3.0, max_u=9.0)
    )
    assert align.command(yawed, ACT).u == pytest.approx(-3.0 * 0.2, rel=1e-6)


def test_single_wall_auto_set_point_holds_its_distance_when_slower() -> None:
    law = SingleWall(SingleWallConfig(roi="fl", side="left", c="auto", k=1.0, max_u=5.0))
    at = {"selected_at": 0.0}
    law.command({"fl": reading(1.0, "fl")}, ControlState(0.0, "act", {**at, "sensed_v": 0.5}))
    assert law.c == pytest.approx(1.0)
    # the same wall distance sensed at 0.25 m/s reads twice the tau: no turn
    slow = ControlState(1.0, "act", {**at, "sensed_v": 0.25})
    assert law.command({"fl": reading(2.0, "fl")}, slow).u == pytest.approx(0.0)
    # sensed at 0.25 m/s but reading 1.5 s: nearer than the set point, turns away
    assert law.command({"fl": reading(1.5, "fl")}, slow).u == pytest.approx(-0.25)
    # faster than c was sensed at: the tau as read (the distance held grows with speed)
    fast = ControlState(1.0, "act", {**at, "sensed_v": 1.0})
    assert law.command({"fl": reading(0.5, "fl")}, fast).u == pytest.approx(-0.5)
    # without the speed (a caller that does not give it), taus are compared as read
    plain = SingleWall(SingleWallConfig(roi="fl", side="left", c="auto", k=1.0, max_u=5.0))
    plain.command({"fl": reading(1.0, "fl")}, ACT)
    assert plain.command({"fl": reading(2.0, "fl")}, ACT).u == pytest.approx(1.0)


def test_tau_balancing_fallback_ratio_balances_sides_without_a_complete_pair() -> None:
    cfg = dict(v=1.0, max_u=5.0, pairs=[{"left": "fl", "right": "fr", "k": 0.1},
                                      {"left": "l", "right": "r", "k": 0.1}])  # fmt: skip
    law = TauBalancing(TauBalancingConfig(**cfg, fallback_ratio=2.26))  # type: ignore[arg-type]
    plain = TauBalancing(TauBalancingConfig(**cfg))  # type: ignore[arg-type]
    # S, realistic, seed 6104: l near, only fr on the right: away from the left wall
    view = {"l": reading(1.3, "l"), "fr": reading(9.9, "fr")}
    assert plain.command(view, ACT).u == 0.0
    assert law.command(view, ACT).u == pytest.approx(0.1 * (1.3 / 2.26 - 9.9))
    # a complete pair decides as before; one side without a reading: nothing to balance
    both = {"l": reading(3.0, "l"), "r": reading(4.0, "r"), "fr": reading(2.0, "fr")}
    assert law.command(both, ACT).u == pytest.approx(plain.command(both, ACT).u)
    assert law.command({"l": reading(1.3, "l")}, ACT).u == 0.0


def test_tau_balancing_unseen_max_u_caps_turns_towards_an_unread_outer_roi() -> None:
    cfg = dict(v=1.0, max_u=1.0, pairs=[{"left": "fl", "right": "fr", "k": 0.1},
                                      {"left": "l", "right": "r", "k": 0.1}])  # fmt: skip
    law = TauBalancing(TauBalancingConfig(**cfg, unseen_max_u=0.2))  # type: ignore[arg-type]
    plain = TauBalancing(TauBalancingConfig(**cfg))  # type: ignore[arg-type]
    # L 45 left, posters: fl bare, l looking past the wall's end reads far
    past = {"l": reading(9.3, "l"), "r": reading(4.5, "r"), "fr": reading(3.1, "fr")}
    assert plain.command(past, ACT).u == pytest.approx(0.48)
    assert law.command(past, ACT).u == pytest.approx(0.2)
    # away from the unread side, or with its outer ROI reading: as before
    away = {"l": reading(3.0, "l"), "r": reading(6.0, "r"), "fr": reading(3.1, "fr")}
    assert law.command(away, ACT).u == pytest.approx(plain.command(away, ACT).u)
    assert plain.command(away, ACT).u == pytest.approx(-0.3)
    both = {**past, "fl": reading(4.0, "fl")}
    assert law.command(both, ACT).u == pytest.approx(plain.command(both, ACT).u)
    mirrored = {"r": reading(9.3, "r"), "l": reading(4.5, "l"), "fl": reading(3.1, "fl")}
    assert law.command(mirrored, ACT).u == pytest.approx(-0.2)


def test_tau_balancing_unseen_recent_s_caps_only_a_side_that_read_lately() -> None:
    cfg = dict(v=1.0, max_u=1.0, pairs=[{"left": "fl", "right": "fr", "k": 0.1},
                                      {"left": "l", "right": "r", "k": 0.1}])  # fmt: skip
    law = TauBalancing(TauBalancingConfig(**cfg, unseen_max_u=0.2, unseen_recent_s=5.0))  # type: ignore[arg-type]
    past = {"l": reading(9.3, "l"), "r": reading(4.5, "r"), "fr": reading(3.1, "fr")}
    # a single wall's open side: fl never read, so the turn away from the wall stands
    assert law.command(past, ControlState(t=1.0)).u == pytest.approx(0.48)
    # fl read at 2 s and bare at 4 s: a wall gone bare, capped
    law.command({**past, "fl": reading(4.0, "fl")}, ControlState(t=2.0))
    assert law.command(past, ControlState(t=4.0)).u == pytest.approx(0.2)
    assert law.command(past, ControlState(t=7.0)).u == pytest.approx(0.2)
    # 5 s after its last reading the side counts as open again
    assert law.command(past, ControlState(t=7.5)).u == pytest.approx(0.48)


def test_tau_balancing_near_ratio_keeps_the_outer_pair_when_its_side_is_near() -> None:
    cfg = dict(v=1.0, max_u=1.0, pairs=[{"left": "fl", "right": "fr", "k": 0.1},
                                      {"left": "l", "right": "r", "k": 0.1}])  # fmt: skip
    law = TauBalancing(TauBalancingConfig(**cfg, near_ratio=2.0))  # type: ignore[arg-type]
    plain = TauBalancing(TauBalancingConfig(**cfg))  # type: ignore[arg-type]
    # L 45 left, bernoulli: fl reads its wall near, l looks past the inner corner
    corner = {"fl": reading(1.6, "fl"), "l": reading(14.6, "l"),
              "r": reading(5.6, "r"), "fr": reading(4.2, "fr")}  # fmt: skip
    assert plain.command(corner, ACT).u == pytest.approx(0.64)
    assert law.command(corner, ACT).u == pytest.approx(-0.26)
    mirrored = {"fr": reading(1.6, "fr"), "r": reading(14.6, "r"),
                "l": reading(5.6, "l"), "fl": reading(4.2, "fl")}  # fmt: skip
    assert law.command(mirrored, ACT).u == pytest.approx(0.26)
    # the outer pair not that lopsided, the sum already turning away, or an outer
    # ROI unread: the law as before
    for other in (
        {**corner, "fl": reading(2.2, "fl")},
        {**corner, "l": reading(3.0, "l")},
        {k: v for k, v in corner.items() if k != "fr"},
    ):
        assert law.command(other, ACT).u == pytest.approx(plain.command(other, ACT).u)
    assert plain.command({**corner, "l": reading(3.0, "l")}, ACT).u == pytest.approx(-0.52)


def test_controllers_are_registered(registry: Registry) -> None:
    names = registry.names("controller")
    for name in ("tau_balancing", "single_wall", "turn", "tau_difference"):
        assert name in names


@pytest.mark.parametrize(("side", "sign"), [("left", 1.0), ("right", -1.0)])
def test_single_wall_align_turns_parallel_to_the_fitted_wall(side: str, sign: float) -> None:
    from tauframe.core.types import WallFit

    law = SingleWall(SingleWallConfig(roi="fl", side=side, c=1.0, align_k=2.0, max_u=5.0))
    # the law's ROIs read nothing; the far part of its wall, vanishing 0.3 rad towards
    # the other side, shows in an inner ROI of the other side (yawed at the wall)
    b = -sign * 1.0
    wall = WallFit(a=math.tan(-sign * 0.3) * b, b=b)
    assert wall.side == sign
    readings = {"fl": reading(None, "fl"), "r": RoiReading("r", 8.0, 40, wall)}
    u = law.command(readings, ACT).u
    assert u == pytest.approx(2.0 * -sign * 0.3, rel=1e-6)  # away from the wall
    # a fit of the other side's wall is not this law's wall
    other = WallFit(a=wall.a, b=-b)
    assert law.command({"r": RoiReading("r", 8.0, 40, other)}, ACT).u == 0.0
    # align_k 0 (the default): the fit is ignored
    plain = SingleWall(SingleWallConfig(roi="fl", side=side, c=1.0, max_u=5.0))
    assert plain.command(readings, ACT).u == 0.0


def test_single_wall_c_min_m_floors_the_set_point_in_metres() -> None:
    cfg = dict(roi="fl", side="left", c="auto", k=1.0, max_u=5.0, c_min=1.0, c_max=4.0)
    law = SingleWall(SingleWallConfig(**cfg, c_min_m=1.0))  # type: ignore[arg-type]
    at = {"selected_at": 0.0}
    # engaged at 0.5 m/s 1 s from the wall (0.5 m along the ray): the floor is 1 m, 2 s
    law.command({"fl": reading(1.0, "fl")}, ControlState(0.0, "act", {**at, "sensed_v": 0.5}))
    assert law.c == pytest.approx(2.0)
    # so that reading turns away from the wall, where c_min alone held it
    plain = SingleWall(SingleWallConfig(**cfg))  # type: ignore[arg-type]
    state = ControlState(1.0, "act", {**at, "sensed_v": 0.5})
    plain.command({"fl": reading(1.0, "fl")}, state)
    assert plain.command({"fl": reading(1.0, "fl")}, state).u == pytest.approx(0.0)
    assert law.command({"fl": reading(1.0, "fl")}, state).u == pytest.approx(-1.0)
    # engaged at 1 m/s the floor is c_min's 1 s; at 0.2 m/s c_max still bounds it
    fast = SingleWall(SingleWallConfig(**cfg, c_min_m=1.0))  # type: ignore[arg-type]
    fast.command({"fl": reading(0.8, "fl")}, ControlState(0.0, "act", {**at, "sensed_v": 1.0}))
    assert fast.c == pytest.approx(1.0)
    slow = SingleWall(SingleWallConfig(**cfg, c_min_m=1.0))  # type: ignore[arg-type]
    slow.command({"fl": reading(0.8, "fl")}, ControlState(0.0, "act", {**at, "sensed_v": 0.2}))
    assert slow.c == pytest.approx(4.0)
