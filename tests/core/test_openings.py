"""The opening memory (``tauframe/core/openings.py``): an opening is forgotten when its
side's outer ROI fits the wall along the path again (``commit.forget_open_s``; issue
12, fresh seeds 6106/6107)."""

from __future__ import annotations

from core.test_fit_cues import CFG, frontal, seen, view
from core.test_manoeuvre import SIDES, supervisor

from tauframe.config.settings import SupervisorConfig
from tauframe.core.classify import History
from tauframe.core.direction import closed
from tauframe.core.openings import Openings
from tauframe.core.types import RoiReading, WallFit


def config(**commit: object) -> SupervisorConfig:
    return SupervisorConfig.model_validate(
        {"classify": {**SIDES, "turn_tau_s": 4.0}, "commit": {"open_rise": 0.6, **commit}}
    )


def risen(side: str) -> dict[str, RoiReading]:
    """The outer ROI of ``side`` reading twice the corridor's tau, with no plane fit
    (few features left in it): a rise, real or not."""
    out = view(fl=seen("fl", 0.0, 1.9, 1.0), fr=seen("fr", 0.0, -1.9, 1.0))
    name = "fl" if side == "left" else "fr"
    out[name] = RoiReading(name, 2.0 * float(out[name].value or 0.0), 8, None)
    return out


def test_closed_is_an_outer_roi_fitting_its_own_wall_along_the_path() -> None:
    along = view(fl=seen("fl", 0.05, 1.9, 1.0), fr=frontal("fr", 3.0))
    assert closed(along, CFG, 1.0) and not closed(along, CFG, -1.0)
    # the wall yawed 0.4 rad off the path, or a fit on the other side: not closed
    assert not closed(view(fl=seen("fl", 0.4, 1.9, 1.0)), CFG, 1.0)
    right_wall = RoiReading("fl", 3.0, 30, WallFit(0.01, 0.5))  # nearest on the right
    assert right_wall.wall is not None and right_wall.wall.side == -1.0
    assert not closed(view(fl=right_wall), CFG, 1.0)


def test_openings_forget_a_side_whose_wall_is_fitted_along_the_path_again() -> None:
    cfg = config(forget_open_s=1.0)
    mem = Openings()
    corridor = view(fl=seen("fl", 0.0, 1.9, 1.0), fr=seen("fr", 0.0, -1.9, 1.0))
    hist = History(corridor, 0.65)
    mem.observe(3.0, risen("right"), hist, cfg)
    assert set(mem.sides) == {"right"}
    # 0.65 s on, the right outer ROI fits its wall along the path: too soon to judge
    mem.observe(3.65, corridor, History(risen("right"), 0.65), cfg)
    assert set(mem.sides) == {"right"}
    # 1 s or more after the rise: the wall did not end; forgotten
    mem.observe(4.3, corridor, History(corridor, 0.65), cfg)
    assert mem.sides == {}


def test_openings_keep_a_side_that_still_looks_through_its_opening() -> None:
    for forget in (None, 1.0):
        mem = Openings()
        cfg = config(forget_open_s=forget)
        corridor = view(fl=seen("fl", 0.0, 1.9, 1.0), fr=seen("fr", 0.0, -1.9, 1.0))
        mem.observe(3.0, risen("left"), History(corridor, 0.65), cfg)
        # the left outer ROI now sees the far wall across the way, the right its wall
        past = view(fl=frontal("fl", 6.0), fr=seen("fr", 0.0, -1.9, 1.0))
        for k in range(1, 6):
            mem.observe(3.0 + 0.65 * k, past, History(past, 0.65), cfg)
        assert set(mem.sides) == {"left"}
        # without the setting even the wall fitted along again is kept
        mem.observe(7.0, corridor, History(past, 0.65), cfg)
        assert (set(mem.sides) == {"left"}) is (forget is None)


def test_openings_are_not_recorded_but_still_forgotten_when_the_supervisor_says_so() -> None:
    corridor = view(fl=seen("fl", 0.0, 1.9, 1.0), fr=seen("fr", 0.0, -1.9, 1.0))
    mem = Openings()
    mem.observe(3.0, risen("left"), History(corridor, 0.65), config(), record=False)
    assert mem.sides == {}
    # recorded while moving; then, turning (record False), the wall is along again
    cfg = config(forget_open_s=1.0)
    mem.observe(3.0, risen("right"), History(corridor, 0.65), cfg)
    assert set(mem.sides) == {"right"}
    mem.observe(4.3, corridor, History(corridor, 0.65), cfg, record=False)
    assert mem.sides == {}


def test_forget_open_s_drops_a_stale_rise_before_the_direction_is_chosen() -> None:
    """The supervisor's memory: a rise on the right, then the right outer ROI fitting
    its wall along the path, then a corner whose taus favour nothing: with the
    setting the turn's way is not the stale rise's (right) but ``prefer`` (left)."""
    corner = view(fl=frontal("fl", 3.0), l=frontal("l", 3.0), c=frontal("c", 2.5),
                  r=frontal("r", 3.0), fr=frontal("fr", 3.0))  # fmt: skip
    corridor = view(fl=seen("fl", 0.0, 1.9, 1.0), fr=seen("fr", 0.0, -1.9, 1.0))
    for forget, expected in ((None, -1.0), (1.0, 1.0)):
        sup = supervisor(commit={"open_rise": 0.6, "forget_open_s": forget})
        sup._v = 1.0
        sup.commit(3.0, "corridor", risen("right"), History(corridor, 0.65))
        assert "right" in sup.openings.sides
        sup.commit(4.3, "corridor", corridor, History(corridor, 0.65))
        assert ("right" in sup.openings.sides) is (forget is None)
        sup.commit(4.95, "turn", corner, History(corridor, 0.65))
        assert sup.approach.direction == expected or (
            sup.manoeuvre is not None and sup.manoeuvre.direction == expected
        )


def test_a_rise_while_turning_is_an_opening_once_only_the_other_side_runs_along_a_wall() -> None:
    """``commit.confirm_rise_s``: an S's second corner's wall ends while the robot
    still turns out of the first (gaze_fresh.yaml's sense/act, seed 41)."""
    corridor = view(fl=seen("fl", 0.0, 1.9, 1.0), fr=seen("fr", 0.0, -1.9, 1.0))
    before = float(corridor["fr"].value or 0.0)
    # the left outer ROI along its wall; the right one through the opening
    past = view(fl=seen("fl", 0.0, 1.9, 1.0), fr=frontal("fr", 3.0 * before))
    sank = view(fl=seen("fl", 0.0, 1.9, 1.0), fr=frontal("fr", 1.3 * before))  # not risen
    hist = History(corridor, 0.65)

    def memory(confirm: float | None, then: dict[str, RoiReading], at: float) -> set[str]:
        mem = Openings()
        cfg = config(confirm_rise_s=confirm)
        mem.observe(3.0, risen("right"), hist, cfg, record=False, turning=True)
        assert mem.sides == {} and (set(mem.pending) == {"right"}) is (confirm is not None)
        mem.observe(at, then, History(risen("right"), 0.65), cfg)
        return set(mem.sides)

    assert memory(2.0, past, 3.65) == {"right"}
    assert memory(None, past, 3.65) == set()  # off: the rise is lost, as before
    assert memory(2.0, corridor, 3.65) == set()  # both sides along their walls: no cue
    assert memory(2.0, sank, 3.65) == set()  # the outer ROI fell back: noise, not an end
    assert memory(2.0, past, 5.5) == set()  # too late: the rise has expired
    # at rest nothing is pending: a rise while stopped is no evidence at all
    mem = Openings()
    mem.observe(3.0, risen("right"), hist, config(confirm_rise_s=2.0), record=False)
    assert mem.pending == {}


def test_the_supervisor_keeps_a_rise_pending_while_its_heading_changes() -> None:
    corridor = view(fl=seen("fl", 0.0, 1.9, 1.0), fr=seen("fr", 0.0, -1.9, 1.0))
    for turned, pending in ((0.3, {"right"}), (0.05, set())):
        sup = supervisor(commit={"open_rise": 0.6, "rise_max_turn_rad": 0.1, "confirm_rise_s": 2.0})
        sup._last_readings, sup._last_h, sup.heading.value = corridor, 0.0, turned
        sup._v = 1.0
        sup.commit(1.0, "corridor", risen("right"), History(corridor, 0.65))
        assert set(sup.openings.pending) == pending
        assert set(sup.openings.sides) == {"right"} - pending


def test_openings_driven_since_counts_from_the_first_rise_of_a_remembered_side() -> None:
    cfg = config(memory_s=10.0)
    mem = Openings()
    corridor = view(fl=seen("fl", 0.0, 1.9, 1.0), fr=seen("fr", 0.0, -1.9, 1.0))
    hist = History(corridor, 0.65)
    mem.odometer = 4.0
    mem.observe(3.0, risen("left"), hist, cfg)
    assert mem.driven_since("left", 3.0, cfg.commit.memory_s) == 0.0
    assert mem.driven_since("right", 3.0, cfg.commit.memory_s) is None
    # a second rise of the same opening does not restart the count
    mem.odometer = 6.5
    mem.observe(5.6, risen("left"), hist, cfg)
    assert mem.driven_since("left", 5.6, 10.0) == 2.5
    # older than memory_s since its last rise: forgotten, and a new rise counts afresh
    assert mem.driven_since("left", 15.7, 10.0) is None
    mem.odometer = 20.0
    mem.observe(16.0, risen("left"), hist, cfg)
    assert mem.driven_since("left", 16.0, 10.0) == 0.0
    mem.clear()
    assert mem.driven_since("left", 16.0, 10.0) is None


def test_openings_forget_the_odometer_with_the_side() -> None:
    cfg = config(forget_open_s=1.0, memory_s=10.0)
    mem = Openings()
    corridor = view(fl=seen("fl", 0.0, 1.9, 1.0), fr=seen("fr", 0.0, -1.9, 1.0))
    mem.odometer = 3.0
    mem.observe(3.0, risen("right"), History(corridor, 0.65), cfg)
    assert mem.driven_since("right", 3.0, 10.0) == 0.0
    mem.odometer = 4.3
    mem.observe(4.3, corridor, History(corridor, 0.65), cfg)  # its wall along the path
    assert mem.driven_since("right", 4.3, 10.0) is None and mem.opened_at_m == {}
