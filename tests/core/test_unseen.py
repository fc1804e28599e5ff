"""Sparse views and sharp corners (issue 12's suite: posters and realistic walls, the
135 degree L): a window value seen in too few frames, a side with no reading, a robot
yawed at a wall that shows no features, and the gates that start and end a
manoeuvre by the room the inner ROIs see."""

from __future__ import annotations

import pytest
from core.test_manoeuvre import CORRIDOR, SIDES, rd, supervisor
from pydantic import ValidationError

from tauframe.config.settings import Classify, SupervisorConfig
from tauframe.core.approach import near, room_ahead
from tauframe.core.classify import average_readings
from tauframe.core.direction import open_side
from tauframe.core.manoeuvre import Manoeuvre
from tauframe.core.types import Command


def test_average_readings_min_fraction_drops_a_value_seen_in_one_frame() -> None:
    one = rd(None, None, 2.3, None, None)
    none = rd(None, None, None, None, None)
    window = [none, one, none, none]
    assert average_readings(window)["c"].value == 2.3  # the old mean: one frame decides
    assert average_readings(window, "mean", 0.5)["c"].value is None
    assert average_readings([one, one, none, none], "mean", 0.5)["c"].value == 2.3


def test_average_readings_median_ignores_one_outlier() -> None:
    window = [rd(None, None, v, None, None) for v in (5.0, 5.2, 0.4, 5.1)]
    assert abs(average_readings(window)["c"].value - 3.925) < 1e-9  # type: ignore[operator]
    assert average_readings(window, "median")["c"].value == 5.05


def test_open_side_towards_a_seen_side_that_reads_farther_than_ahead() -> None:
    cfg = Classify.model_validate({**SIDES})
    # yawed at a featureless left wall: the centre sees it near, the right is far
    yawed = rd(None, None, 2.2, 4.1, 8.6)
    assert open_side(yawed, cfg, None) == -1.0
    # an L to the left: the right wall nearer than the wall ahead, the left empty
    l_left = rd(None, None, 3.5, 2.9, 2.4)
    assert open_side(l_left, cfg, None) == 1.0
    # no centre reading: the empty side, as before
    assert open_side(rd(None, None, None, 4.1, 8.6), cfg, None) == 1.0


def test_unseen_speed_caps_a_one_sided_view_and_the_start() -> None:
    sup = supervisor(unseen_speed=0.5)
    assert sup._v_cap == 0.5  # nothing seen yet
    both = sup._governed(Command(1.0, 0.0, "balance", "act"), CORRIDOR)
    assert both.v == 1.0
    one = sup._governed(Command(1.0, 0.0, "balance", "act"), rd(None, None, None, 4.8, 3.0))
    assert one.v == 0.5
    assert supervisor()._v_cap == float("inf")  # off by default


def test_exit_waits_for_room_ahead_and_a_near_inner_roi_starts_a_turn() -> None:
    """A sharp (135 degree) corner: mid-turn both sides see walls, so the class reads
    "corridor" with the wall ahead a metre away; and on the way in, the oblique wall
    is neither flat nor in the centre, only close in an inner ROI."""
    cfg = supervisor(commit={"exit_free_m": 1.5, "near_m": 0.8}).config
    mid_turn = rd(1.4, 1.6, None, 2.0, 2.2)  # inner: 1.6 s x 0.5 m/s = 0.8 m
    assert not room_ahead(mid_turn, cfg, 0.5)
    assert room_ahead(rd(2.9, 4.7, None, 4.8, 3.0), cfg, 0.5)  # 2.35 m: a corridor again
    assert near(rd(2.5, 1.2, None, 4.0, 4.5), cfg, 0.5)  # 0.6 m on the left: across the way
    assert not near(mid_turn, cfg, 0.5)
    off = supervisor().config
    assert room_ahead(mid_turn, off, 0.5) and not near(rd(2.5, 1.2, None, 4.0, 4.5), off, 0.5)


def test_exit_on_room_ends_a_turn_the_class_hysteresis_would_hold() -> None:
    """Slowed to the committed speed, the centre's tau of a wall 4.5 m away reads 9 s,
    under the class's exit threshold (2.5 x turn_tau_s): "turn" goes on although the
    way ahead is open, and the body turns on past the corridor into its wall."""
    open_ahead = rd(19.3, 23.4, 9.1, 7.4, None)
    for exit_on, ends in (("class", False), ("room", True)):
        sup = supervisor(commit={"exit_free_m": 1.5, "exit_on": exit_on, "exit_windows": 1})
        sup.manoeuvre, sup.heading.value, sup._v = Manoeuvre(0.0, 0.0, -1.0), -0.8, 0.5
        assert sup.classify(open_ahead) == "corridor"  # without the hysteresis
        sup._last_env = "turn"
        env = sup.classify(open_ahead)
        assert env == "turn"  # with it
        sup.commit(5.0, env, open_ahead, None)
        assert (sup.manoeuvre is None) is ends


def test_exit_on_room_needs_exit_free_m() -> None:
    with pytest.raises(ValidationError, match="exit_on: room needs exit_free_m"):
        SupervisorConfig.model_validate({"commit": {"exit_on": "room"}})
