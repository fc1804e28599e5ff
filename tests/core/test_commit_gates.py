"""The gates added against the failure causes of docs/robustness.md (issue 12):
rises ignored while turning, a completed turn not carried into the next corner,
exits after several "corridor again" windows, a speed cap while committed, and
one-sided classes only after several windows."""

from __future__ import annotations

from typing import Any

import pytest
from core.test_manoeuvre import (
    BLIND,
    CORNER,
    CORRIDOR,
    SIDES,
    Body,
    drive,
    rd,
    side_opened,
    supervisor,
)
from tauframe.plugins.controllers.single_wall import SingleWall, SingleWallConfig

from tauframe.config.settings import SupervisorConfig
from tauframe.core.classify import History
from tauframe.core.manoeuvre import choose_direction, choose_direction_rule
from tauframe.core.types import ControlState, RoiReading, WallFit


def test_a_rise_while_the_heading_changes_is_not_an_opening() -> None:
    for turned, recorded in ((0.3, False), (0.05, True)):
        sup = supervisor(commit={"rise_max_turn_rad": 0.1})
        sup._last_readings, sup._last_h, sup.heading.value = CORRIDOR, 0.0, turned
        sup._v = 1.0
        sup.commit(1.0, "corridor", side_opened("left"), History(CORRIDOR, 0.65))
        assert ("left" in sup.openings.sides) is recorded


def test_a_completed_turn_is_not_continued_into_the_next_corner() -> None:
    cfg = SupervisorConfig.model_validate(
        {
            "classify": {"left": ["l", "fl"], "right": ["r", "fr"], "centre": "c"},
            "commit": {"continue_s": 3.0, "continue_max_rad": 1.0},
        }
    )
    right_open = rd(2.8, 2.9, 2.5, 3.4, 3.3)  # the right side farther: open_side says right
    # the last turn (left) got 1.5 rad, 1 s ago: a completed corner, choose afresh
    assert choose_direction(5.0, {}, (4.0, 1.0, 1.5), right_open, None, cfg) == -1.0
    # it stopped short at 0.3 rad: carry on the same way
    assert choose_direction(5.0, {}, (4.0, 1.0, 0.3), right_open, None, cfg) == 1.0
    # too long ago: afresh
    assert choose_direction(9.0, {}, (4.0, 1.0, 0.3), right_open, None, cfg) == -1.0


def turn_length(**commit: Any) -> float:
    body = Body(0.0)
    sup = supervisor(commit=commit)
    frames = drive(sup, [(CORRIDOR, 1.3), (CORNER, 0.65), (CORRIDOR, 6.0)], body)
    turn_t = [t for t, d, _ in frames if d.env == "turn" and d.command.phase == "act"]
    return max(turn_t) - min(turn_t)


def test_exit_waits_for_several_corridor_windows() -> None:
    one, two = turn_length(exit_windows=1), turn_length(exit_windows=2)
    assert two >= one + 0.6  # one more sense/act cycle (0.65 s) of turning


def test_commit_speed_caps_the_turn() -> None:
    frames = drive(supervisor(commit={"speed": 0.2}), [(CORRIDOR, 1.3), (CORNER, 2.0)], None)
    vs = [d.command.v for _, d, _ in frames if d.env == "turn" and d.command.phase == "act"]
    assert vs and max(vs) <= 0.2


def test_one_sided_class_only_after_wall_windows() -> None:
    sup = supervisor(
        classify={
            "left": ["l", "fl"],
            "right": ["r", "fr"],
            "centre": "c",
            "turn_tau_s": 4.0,
            "wall_windows": 3,
        }
    )
    seq = ["corridor", "wall_left", "wall_left", "wall_left", "corridor", "wall_right", "wall_left"]
    out = [sup._gate_wall(e) for e in seq]
    assert out == [
        "corridor",
        "corridor",
        "corridor",
        "wall_left",
        "corridor",
        "corridor",
        "corridor",
    ]
    # before both sides were ever seen, a one-sided view is all there is: at once
    fresh = supervisor(classify={"left": ["l", "fl"], "right": ["r", "fr"], "wall_windows": 3})
    assert [fresh._gate_wall(e) for e in ("wall_left", "wall_left", "corridor", "wall_left")] == [
        "wall_left",
        "wall_left",
        "corridor",
        "corridor",
    ]
    default = supervisor()
    assert default._gate_wall("wall_left") == "wall_left"  # wall_windows 1: at once


def test_single_wall_auto_set_point_is_bounded() -> None:
    law = SingleWall(SingleWallConfig(roi="fl", side="left", c="auto", c_min=1.0, c_max=4.0))
    state = ControlState(t=0.0, phase="act", extras={"selected_at": 0.0})
    law.command(rd(20.0, 4.0, None, None, None), state)
    assert law.c == 4.0
    law.command(rd(0.5, 4.0, None, None, None), ControlState(1.0, "act", {"selected_at": 1.0}))
    assert law.c == 1.0


def test_both_outer_rois_rising_into_a_uniform_view_in_one_window_is_a_t() -> None:
    """A T: both walls end together, and both outer ROIs then see the far wall (a
    uniform view). Seen in one window, both are openings (it was order-dependent:
    neither was recorded, and the branch fell to a near tie of the taus)."""
    sup = supervisor(classify={**SIDES, "turn_tau_s": 4.0, "flat": 1.35})
    sup._last_readings, sup._v = rd(2.6, 6.6, 6.6, 6.9, 2.6), 1.0
    both = rd(6.1, 6.2, 6.8, 6.1, 6.1)  # uniform: the T's far wall through both openings
    sup.commit(1.0, "corridor", both, History(rd(2.6, 6.6, 6.6, 6.9, 2.6), 0.65))
    assert set(sup.openings.sides) == {"left", "right"}


def test_a_t_reading_gives_way_to_clearly_more_room_on_one_side() -> None:
    cfg = SupervisorConfig.model_validate(
        {"classify": {**SIDES}, "commit": {"prefer": "left", "free_margin": 0.09}}
    )
    opened = {"left": 4.0, "right": 4.5}  # both within tie_s: the memory says T
    s_corner = rd(3.1, 3.3, 3.5, 3.7, 4.2)  # right clearly farther (-0.11): an S's corner
    assert choose_direction(5.0, opened, None, s_corner, None, cfg) == -1.0
    t_view = rd(3.0, 3.1, 2.5, 3.2, 3.1)  # about even: a T, prefer decides
    assert choose_direction(5.0, opened, None, t_view, None, cfg) == 1.0


def test_a_tie_with_no_branch_asked_is_decided_by_the_readings() -> None:
    """Both sides opened within tie_s, the mirrored sum within free_margin: with
    ``prefer`` set (a T's branch) it decides; with none set (the default) the
    readings do (``open_side``: the outermost pair here reads the right 1.3 x
    farther), not a fixed left. Away from a T such a tie was one real opening and one
    sparse wall's gap: a fixed left was right in 4 of 12 (issue 12)."""
    opened = {"left": 4.0, "right": 4.5}
    right = rd(3.0, 3.6, 2.5, 3.3, 3.9)  # pairs sum -0.6/13.8: under the margin
    left = rd(3.9, 3.3, 2.5, 3.6, 3.0)  # its mirror image
    cases = [("left", right, 1.0), ("right", left, -1.0), (None, right, -1.0), (None, left, 1.0)]
    for prefer, view, expected in cases:
        cfg = SupervisorConfig.model_validate(
            {"classify": {**SIDES}, "commit": {"prefer": prefer, "free_margin": 0.09}}
        )
        assert choose_direction(5.0, opened, None, view, None, cfg) == expected
    assert SupervisorConfig.model_validate({}).commit.prefer is None


def test_choose_direction_rule_names_the_carry_on_and_the_fresh_choice() -> None:
    cfg = SupervisorConfig.model_validate(
        {
            "classify": {"left": ["l", "fl"], "right": ["r", "fr"], "centre": "c"},
            "commit": {"continue_s": 3.0, "continue_max_rad": 1.0},
        }
    )
    right_open = rd(2.8, 2.9, 2.5, 3.4, 3.3)
    short, done = (4.0, 1.0, 0.3), (4.0, 1.0, 1.5)
    assert choose_direction_rule(5.0, {}, short, right_open, None, cfg) == (1.0, "continue")
    d, rule = choose_direction_rule(5.0, {}, done, right_open, None, cfg)
    assert d == -1.0 and rule.startswith("open_side/")
    # a wall seen to end on the left, 2 s ago, within the memory: that side
    assert choose_direction_rule(5.0, {"left": 3.0}, None, right_open, None, cfg) == (
        1.0,
        "opened",
    )


def test_choose_direction_reverse_min_m_keeps_a_turn_one_side_would_undo() -> None:
    """A 135 degree L (quick form, skid-steer, bernoulli, seed 1): the left turn ended
    blind 1.3 rad in, the fallback rotated on in place, and the first view (r alone, 9
    features, a fit putting the wall on the left) turned the robot back right."""
    base = {"classify": {**SIDES}, "commit": {"continue_s": 3.0, "continue_max_rad": 1.0}}
    wall_left = WallFit(a=0.6, b=-1.0)  # nearest on the left
    one_side = {
        **rd(None, None, None, None, None),
        "r": RoiReading("r", 1.8, 9, wall_left),
    }
    ended = (13.7, 1.0, 1.3)  # left, past continue_max_rad: not carried on by itself
    off = SupervisorConfig.model_validate(base)
    assert choose_direction_rule(15.0, {}, ended, one_side, None, off, driven=0.02) == (
        -1.0,
        "open_side/one_side_fit",
    )
    on = SupervisorConfig.model_validate(
        {**base, "commit": {**base["commit"], "reverse_min_m": 0.5}}
    )
    assert choose_direction_rule(15.0, {}, ended, one_side, None, on, driven=0.02) == (
        1.0,
        "continue_single_side",
    )
    # driven away since, or too long ago, or no odometer: the rule's choice stands
    for t, driven in ((15.0, 0.8), (17.0, 0.02), (15.0, None)):
        d, rule = choose_direction_rule(t, {}, ended, one_side, None, on, driven=driven)
        assert (d, rule) == (-1.0, "open_side/one_side_fit")
    # a rule that reads both sides still turns back (an overshoot corrected)
    both = rd(2.8, 2.9, 2.5, 3.4, 3.3)
    d, rule = choose_direction_rule(15.0, {}, ended, both, None, on, driven=0.02)
    assert d == -1.0 and rule.startswith("open_side/")


def test_supervisor_measures_the_metres_since_the_last_turn_for_reverse_min_m() -> None:
    """The supervisor's side of ``reverse_min_m``: the odometer is kept where a turn
    ends, and a new turn's direction is chosen with the metres driven since."""
    commit = {"continue_s": 3.0, "continue_max_rad": 1.0, "reverse_min_m": 0.5}
    sup = supervisor(commit=commit)
    drive(sup, [(CORRIDOR, 1.3), (CORNER, 4.55), (BLIND, 1.3)], Body(0.0))
    assert sup._ended is not None and sup.manoeuvre is None  # the turn ended blind
    t_end, way, turned = sup._ended
    assert turned is not None and turned > 1.0  # past continue_max_rad: not carried on
    assert sup._ended_odo > 0.0 and sup._odo == pytest.approx(sup._ended_odo)  # in place
    one_side = {**BLIND, "r": RoiReading("r", 1.8, 9, WallFit(a=0.6, b=-1.0))}
    sup._v = 0.3
    sup.commit(t_end + 1.0, "turn", one_side, None)
    assert (sup.approach.direction, sup.approach.rule) == (way, "continue_single_side")
    # the same view after driving on: the single-side rule's way
    sup.manoeuvre, sup.approach.since = None, None
    sup._odo += 1.0
    sup.commit(t_end + 1.5, "turn", one_side, None)
    assert sup.approach.direction == -way and sup.approach.rule == "open_side/one_side_fit"
