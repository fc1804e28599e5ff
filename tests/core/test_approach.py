"""``commit.approach_m``: a classified turn is driven towards, straight and slowly,
until the wall ahead is near, and only then turned, in a direction chosen then
(issue 12: turns begun 4 m before a corner, before its opening, hit its near wall)."""

from __future__ import annotations

from typing import Any

from core.test_manoeuvre import BLIND, CORRIDOR, SIDES, Body, drive, rd, supervisor

from tauframe.config.settings import Commit, SupervisorConfig
from tauframe.core.approach import Approach, approach_ended
from tauframe.core.supervisor import Decision

# the wall ahead 3.5 s away at 1 m/s (a turn), the right side a little farther
FAR = rd(3.0, 3.1, 3.5, 2.9, 3.4)
# the same sensed at half the speed (every tau doubles), then with the left wall
# ended (its outer ROI sees through the opening)
FAR_SLOW = rd(6.0, 6.2, 7.0, 5.8, 6.8)
FAR_SLOW_LEFT_OPEN = rd(12.0, 6.2, 7.0, 5.8, 6.8)
# a metre or less ahead at the approach speed; the right side still farther
NEAR = rd(1.6, 1.5, 1.2, 1.4, 1.9)


def acts(frames: list[tuple[float, Decision, float]], t0: float, t1: float) -> list[Decision]:
    return [d for t, d, _ in frames if t0 <= t < t1 and d.command.phase == "act"]


def script(**commit: Any) -> list[tuple[float, Decision, float]]:
    sup = supervisor(commit={"open_rise": 0.6, **commit})
    parts = [(CORRIDOR, 1.3), (FAR, 0.65), (FAR_SLOW, 0.65), (FAR_SLOW_LEFT_OPEN, 1.3)]
    parts.append((NEAR, 3.0))
    return drive(sup, parts, Body(0.0))


def test_approach_drives_straight_on_until_the_wall_is_near() -> None:
    frames = script(approach_m=1.0, approach_speed=0.5)
    far = acts(frames, 1.3, 3.9)
    assert far and all(d.env == "turn" for d in far)
    assert all(d.command.u == 0.0 and d.command.v <= 0.5 for d in far)
    near = acts(frames, 3.9, 6.9)
    assert near[0].env == "turn" and abs(near[0].command.u) >= 0.5


def test_approach_keeps_the_direction_chosen_when_the_turn_was_classified() -> None:
    # chosen on the first "turn" window, where the right side read farther
    at_once = [d for d in acts(script(), 1.3, 6.9) if d.command.u != 0.0]
    assert at_once[0].command.u < 0.0
    # approached: the left wall's end seen on the way does not change it (chosen
    # late, close to the corner, directions went wrong more often)
    approached = [d for d in acts(script(approach_m=1.0), 1.3, 6.9) if d.command.u != 0.0]
    assert approached[0].command.u < 0.0


def config(**commit: Any) -> SupervisorConfig:
    return SupervisorConfig.model_validate(
        {"classify": {**SIDES, "turn_tau_s": 4.0}, "commit": commit}
    )


def test_approach_step_starts_at_once_without_a_reading_ahead_or_blind() -> None:
    cfg = config(approach_m=1.5)
    assert Approach().step(0.0, "turn", FAR, cfg, 1.0) == "approach"
    no_inner = rd(3.0, None, None, None, 3.4)
    assert Approach().step(0.0, "turn", no_inner, cfg, 1.0) == "start"
    a = Approach()
    assert a.step(0.0, "turn", FAR, cfg, 1.0) == "approach"
    assert a.step(0.65, "blind", BLIND, cfg, 1.0) == "start" and not a.active
    assert Approach().step(0.0, "turn", FAR, config(), 1.0) == "start"  # off


def test_approach_step_ends_on_distance_time_or_a_recent_turn() -> None:
    cfg = config(approach_m=1.5, approach_max_s=4.0, continue_s=3.0)
    a = Approach()
    assert a.step(0.0, "turn", FAR, cfg, 1.0) == "approach"  # 2.9 m ahead
    assert a.step(0.65, "turn", FAR, cfg, 0.5) == "start"  # 1.45 m at 0.5 m/s
    a = Approach()
    assert a.step(0.0, "turn", FAR, cfg, 1.0) == "approach"
    assert a.step(3.9, "wall_left", FAR, cfg, 1.0) == "approach"
    assert a.step(4.0, "turn", FAR, cfg, 1.0) == "start"  # approach_max_s
    # within continue_s of the last manoeuvre's end: the same corner, at once
    assert Approach().step(10.0, "turn", FAR, cfg, 1.0, ended=8.0) == "start"
    assert Approach().step(10.0, "turn", FAR, cfg, 1.0, ended=6.0) == "approach"


def test_approach_step_is_cancelled_by_room_ahead_not_the_class() -> None:
    cfg = config(approach_m=1.5, exit_windows=2)
    a = Approach()
    assert a.step(0.0, "turn", FAR, cfg, 1.0) == "approach"  # 2.9 m ahead
    # at half the speed the same wall reads twice the tau: "corridor", still 2.9 m
    assert a.step(0.65, "corridor", FAR_SLOW, cfg, 0.5) == "approach"
    assert a.step(1.3, "corridor", FAR_SLOW, cfg, 0.5) == "approach"
    far_away = rd(9.0, 9.1, 9.5, 8.9, 9.4)  # 8.9 m: the turn was a false one
    assert a.step(1.95, "corridor", far_away, cfg, 1.0) == "approach"
    assert a.step(2.6, "turn", FAR, cfg, 1.0) == "approach"  # not in a row
    assert a.step(3.25, "corridor", far_away, cfg, 1.0) == "approach"
    assert a.step(3.9, "corridor", far_away, cfg, 1.0) == "cancel" and not a.active


def test_approach_ending_on_a_corridor_window_turns_on_that_decision() -> None:
    # slowed for the approach, the corner reads "corridor" when it is near: the
    # decision that starts the turn must turn (the committed direction, right here),
    # not drive an act phase on the corridor law, which here steers left
    near_corridor = rd(2.3, 3.2, None, 2.8, 2.0)  # 1.4 m ahead at 0.5 m/s
    sup = supervisor(commit={"approach_m": 1.5, "approach_speed": 0.5})
    parts = [(CORRIDOR, 1.3), (FAR, 0.65), (FAR_SLOW, 0.65), (near_corridor, 1.3)]
    frames = drive(sup, parts, Body(0.0))
    after = acts(frames, 2.6, 3.9)
    assert after, "no act phase after the approach"
    assert after[0].env == "turn"
    assert after[0].command.u <= -0.5  # min_u (default), towards the chosen side (right)


def test_approach_step_ends_once_driven_past_the_opening() -> None:
    # commit.approach_open_m: a corner sharper than 90 degrees opens metres before
    # its wall ahead comes within approach_m; driven that far since, it turns there
    cfg = config(approach_m=1.5, approach_open_m=5.0)
    a = Approach()
    assert a.step(0.0, "turn", FAR, cfg, 1.0, past_open_m=3.0) == "approach"
    assert not a.past_open
    assert a.step(0.65, "turn", FAR, cfg, 1.0, past_open_m=4.99) == "approach"
    assert a.step(1.3, "turn", FAR, cfg, 1.0, past_open_m=5.0) == "start"
    assert a.past_open and not a.active
    # no opening remembered on the turn's side, or the setting off: approached as before
    assert Approach().step(0.0, "turn", FAR, cfg, 1.0, past_open_m=None) == "approach"
    off = config(approach_m=1.5)
    assert Approach().step(0.0, "turn", FAR, off, 1.0, past_open_m=9.0) == "approach"
    # a start on distance ahead is not one past the opening
    b = Approach()
    assert b.step(0.0, "turn", NEAR, cfg, 1.0, past_open_m=1.0) == "start" and not b.past_open


def turned_by(approach_open_rad: float) -> float:
    """The heading a committed left turn reached: the left wall ends (its outer ROI
    rises) 2 s before the turn is classified, so at 1 m/s the robot is 2 m past the
    rise, and with approach_open_m 1.0 the turn starts at once, far from the wall
    ahead; the corridor's room ahead then comes back at once."""
    sup = supervisor(
        commit={"open_rise": 0.6, "approach_m": 1.0, "approach_open_m": 1.0,
                "approach_open_rad": approach_open_rad, "min_heading_rad": 0.5, "min_u": 1.0,
                "exit_windows": 1, "exit_on": "room", "exit_free_m": 1.0}
    )
    left_open = rd(5.5, 4.7, None, 4.8, 3.0)  # the far-left ROI sees through the opening
    parts = [(CORRIDOR, 1.3), (left_open, 1.95), (FAR, 0.65), (CORRIDOR, 5.0)]
    frames = drive(sup, parts, Body(0.0))
    turning = [i for i, (_, d, _) in enumerate(frames) if d.command.u >= 0.5]
    assert turning, "no committed left turn"
    return frames[turning[-1] + 1][2]  # the heading once its last act phase is done


def test_a_turn_begun_past_its_opening_turns_on_to_approach_open_rad() -> None:
    # begun early, a corner's turn sees room ahead long before it is done (a 135
    # degree corner's at 0.4 rad): it may not end before approach_open_rad
    assert 1.2 <= turned_by(1.2) <= 1.2 + 0.5  # at most two act phases on
    assert turned_by(0.5) < 1.0


def test_approach_reckon_goes_on_through_bare_inner_rois_until_the_room_is_driven() -> None:
    # sparse posters: the inner ROIs go bare metres before the wall ahead; the room
    # they last read, less the metres driven since, keeps the approach going
    bare = rd(3.0, None, None, None, 3.4)
    cfg = config(approach_m=1.5, approach_reckon=True)
    a = Approach()
    assert a.step(0.0, "turn", FAR, cfg, 1.0, odometer=10.0) == "approach"  # 2.9 m ahead
    assert a.step(0.65, "corridor", bare, cfg, 0.5, odometer=10.5) == "approach"  # 2.4 m
    assert a.step(1.3, "turn", bare, cfg, 0.5, odometer=11.3) == "approach"  # 1.6 m
    assert a.step(1.95, "turn", bare, cfg, 0.5, odometer=11.45) == "start"  # 1.45 m
    # a fresh reading replaces the reckoned room
    b = Approach()
    assert b.step(0.0, "turn", FAR, cfg, 1.0, odometer=0.0) == "approach"
    assert b.step(0.65, "turn", FAR_SLOW, cfg, 0.5, odometer=1.0) == "approach"  # 2.9 m
    assert b.step(1.3, "turn", bare, cfg, 0.5, odometer=2.3) == "approach"  # 1.6 m
    # never read in this approach, blind, or the setting off: at once, as before
    assert Approach().step(0.0, "turn", bare, cfg, 1.0, odometer=0.0) == "start"
    c = Approach()
    assert c.step(0.0, "turn", FAR, cfg, 1.0, odometer=0.0) == "approach"
    assert c.step(0.65, "blind", BLIND, cfg, 0.5, odometer=0.3) == "start"
    d = Approach()
    off = config(approach_m=1.5)
    assert d.step(0.0, "turn", FAR, off, 1.0, odometer=0.0) == "approach"
    assert d.step(0.65, "turn", bare, off, 0.5, odometer=0.3) == "start"


def test_approach_ended_after_a_completed_turn_does_not_skip_the_approach() -> None:
    # commit.approach_continue: short — only a turn stopped short of continue_max_rad
    # makes the next one start at once; after a completed one the corner is new
    short = Commit(continue_max_rad=1.0, approach_continue="short")
    assert approach_ended((8.0, 1.0, 1.9), short) is None  # turned 1.9 rad: done
    assert approach_ended((8.0, 1.0, 0.6), short) == 8.0  # stopped short: carried on
    assert approach_ended((8.0, 1.0, None), short) == 8.0  # no measured turn
    assert approach_ended((8.0, 1.0, 1.9), Commit(continue_max_rad=1.0)) == 8.0  # any
    assert approach_ended(None, short) is None
    cfg = config(approach_m=1.5, continue_s=3.0, continue_max_rad=1.0, approach_continue="short")
    ended = approach_ended((8.0, 1.0, 1.9), cfg.commit)
    assert Approach().step(10.0, "turn", FAR, cfg, 1.0, ended=ended) == "approach"
    ended = approach_ended((8.0, 1.0, 0.6), cfg.commit)
    assert Approach().step(10.0, "turn", FAR, cfg, 1.0, ended=ended) == "start"
