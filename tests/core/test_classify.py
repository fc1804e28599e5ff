"""The classification cues of tauframe/core/classify.py on readings built from
geometry: a frontal wall (every ROI reads D / v), a straight corridor (the Eulerian
tau R / (v tan a) of each ROI's angle), taus falling between decisions, a side whose
features vanish — and the rules that turn them into classes and a turn direction."""

from __future__ import annotations

import math

import pytest

from tauframe.config.settings import Classify
from tauframe.core.classify import (
    History,
    approach,
    classify,
    emptied,
    flat,
    free_distance,
    jumped,
    rose,
    uniform,
)
from tauframe.core.direction import open_side
from tauframe.core.types import RoiReading

NAMES = ("fl", "l", "c", "r", "fr")
SIDES = {"left": ["l", "fl"], "right": ["r", "fr"], "centre": "c"}
ANGLES = {"fl": 35.4, "l": 17.5, "c": 0.0, "r": 17.5, "fr": 35.4}  # paper ROIs, 87 deg camera


def rd(
    taus: dict[str, float | None], counts: dict[str, int] | None = None
) -> dict[str, RoiReading]:
    counts = counts or {}
    return {
        n: RoiReading(n, taus.get(n), counts.get(n, 0 if taus.get(n) is None else 30))
        for n in NAMES
    }


def corridor(half_width: float = 1.925, v: float = 1.0) -> dict[str, RoiReading]:
    """Centred in a straight corridor: tau = R / (v tan a); the centre sees nothing."""
    taus: dict[str, float | None] = {
        n: half_width / (v * math.tan(math.radians(a))) for n, a in ANGLES.items() if a
    }
    return rd({**taus, "c": None})


def frontal(distance: float, v: float = 1.0) -> dict[str, RoiReading]:
    """A wall square to the heading: every point of it has tau = D / v."""
    return rd({n: distance / v for n in NAMES})


CFG = Classify.model_validate({**SIDES, "turn_tau_s": 4.0, "flat": 1.2})


def test_flat_fires_at_a_frontal_wall_within_the_threshold_only() -> None:
    assert flat(frontal(3.0), CFG) and classify(frontal(3.0), CFG) == "turn"
    assert not flat(frontal(5.0), CFG)  # beyond approach_tau_s (= turn_tau_s, 4 s)
    # no centre reading (a sparse wall ahead) is enough: the side ROIs agree
    no_centre = rd({"fl": 3.0, "l": 3.1, "r": 2.9, "fr": 3.0})
    assert classify(no_centre, CFG) == "turn"


def test_flat_does_not_fire_in_a_corridor_even_when_narrow() -> None:
    for half_width in (0.8, 1.925, 3.0):
        readings = corridor(half_width)
        assert not flat(readings, CFG)
        assert classify(readings, CFG) == "corridor"


def test_flat_needs_an_inner_and_outer_pair_or_three_readings() -> None:
    # a single wall ahead seen by one side only, nothing on the other: still a wall
    assert flat(rd({"fl": 2.0, "l": 2.1}), CFG)
    # two unrelated ROIs (one per side) agreeing by chance say nothing
    assert not flat(rd({"l": 2.0, "r": 2.1}), CFG)
    # along a single wall the inner ROI reads farther: not flat
    wall = corridor()
    assert not flat(rd({"fl": wall["fl"].value, "l": wall["l"].value}), CFG)


def test_approach_fires_when_both_sides_fall_at_about_one_second_per_second() -> None:
    cfg = CFG.model_copy(update={"approach_rate": 0.8, "flat": None})
    before = rd({"fl": 3.6, "l": 5.0, "r": 5.0, "fr": 3.6})
    falling = rd({"fl": 3.0, "l": 4.4, "r": 4.4, "fr": 3.0})  # 0.6 s less after 0.65 s
    assert approach(falling, cfg, History(before, 0.65))
    assert classify(falling, cfg, history=History(before, 0.65)) == "turn"
    slow = rd({"fl": 3.4, "l": 4.8, "r": 4.8, "fr": 3.4})  # 0.3 s per s: drift, not a wall
    assert not approach(slow, cfg, History(before, 0.65))
    one_side = rd({"fl": 3.0, "l": 4.4, "r": 5.0, "fr": 3.6})  # veering left: one side falls
    assert not approach(one_side, cfg, History(before, 0.65))


def test_approach_and_jump_rescale_for_a_change_of_speed() -> None:
    """Slowing from 1 to 0.5 m/s doubles every tau; neither cue may call that a turn,
    and a fall hidden by the slow-down is still found."""
    cfg = CFG.model_copy(update={"approach_rate": 0.8, "jump": 0.3, "flat": None})
    fast, slow = corridor(v=1.0), corridor(v=0.5)
    assert jumped(slow, cfg, History(fast, 0.65))  # taken at face value: a jump
    assert not jumped(slow, cfg, History(fast, 0.65, scale=2.0))
    before = rd({"fl": 3.6, "l": 3.9, "r": 3.9, "fr": 3.6})  # at 1 m/s: 3.6 m, 3.9 m
    after = rd({"fl": 6.0, "l": 6.6, "r": 6.6, "fr": 6.0})  # at 0.5 m/s, 0.6 m nearer
    assert approach(
        after, cfg.model_copy(update={"approach_tau_s": 8.0}), History(before, 0.65, 2.0)
    )


def test_emptied_side_is_an_opening_and_sets_the_direction() -> None:
    cfg = CFG.model_copy(update={"empty": 0.3, "flat": None})
    before = corridor()
    after = rd(
        {"fl": None, "l": None, "r": before["r"].value, "fr": before["fr"].value},
        {"fl": 2, "l": 3, "r": 30, "fr": 30},
    )
    assert emptied(after, cfg, History(before, 0.65)) == {"left"}
    assert classify(after, cfg, history=History(before, 0.65)) == "turn"
    assert open_side(after, cfg, History(before, 0.65)) == 1.0
    # a sparse side that never had 10 features is no opening
    sparse = rd({"r": 4.0, "fr": 3.0}, {"fl": 4, "l": 3, "r": 30, "fr": 30})
    assert emptied(rd({"r": 4.0, "fr": 3.0}), cfg, History(sparse, 0.65)) == set()


@pytest.mark.parametrize(
    ("taus", "expected"),
    [
        ({"fl": 3.8, "l": 3.9, "r": 3.4, "fr": 3.3}, 1.0),  # left farther: the opening
        ({"fl": 3.3, "l": 3.4, "r": 3.9, "fr": 3.8}, -1.0),
        ({"fl": 2.0, "l": 2.2, "c": 1.8}, -1.0),  # an obstacle on the left, nothing right
        ({"r": 2.0, "fr": 2.2}, 1.0),
        ({"fl": 3.0, "l": 3.0, "r": 3.0, "fr": 3.0}, 1.0),  # a tie: prefer (left)
    ],
)
def test_open_side(taus: dict[str, float | None], expected: float) -> None:
    assert open_side(rd(taus), CFG, None) == expected


def test_open_side_tie_follows_prefer() -> None:
    assert open_side(frontal(3.0), CFG, None, prefer="right") == -1.0


def test_free_distance_is_the_nearest_tau_times_speed() -> None:
    assert free_distance(corridor(), CFG, 1.0) == pytest.approx(
        1.925 / math.tan(math.radians(35.4))
    )
    assert free_distance(corridor(v=0.5), CFG, 0.5) == pytest.approx(
        free_distance(corridor(), CFG, 1.0)
    )
    assert free_distance(rd({"c": 2.0, "l": 9.0}), CFG, 1.0) == 0.0  # wall ahead
    assert free_distance(rd({}), CFG, 1.0) == math.inf


def test_free_distance_ahead_needs_an_inner_roi() -> None:
    side_only = rd({"fr": 5.36})  # the side wall 2.7 m along the heading at 0.5 m/s
    assert free_distance(side_only, CFG, 0.5) == pytest.approx(2.68)
    assert free_distance(side_only, CFG, 0.5, ahead=True) == 0.0
    with_inner = rd({"fr": 5.36, "r": 8.0})
    assert free_distance(with_inner, CFG, 0.5, ahead=True) == pytest.approx(2.68)


def test_rose_marks_the_side_whose_outer_roi_looks_through_an_opening() -> None:
    before = corridor()
    # the left wall ended: fl now sees the far wall at 5.5 s instead of the side wall
    after = rd({**{n: r.value for n, r in before.items()}, "fl": 5.5})
    assert rose(after, CFG, History(before, 0.65), 0.4) == {"left"}
    # an inner ROI's flicker is not an opening (its view is long and sparse)
    noisy = rd({**{n: r.value for n, r in before.items()}, "l": 12.0})
    assert rose(noisy, CFG, History(before, 0.65), 0.4) == set()
    # slowing down doubles every tau; rescaled, nothing rose
    slow = corridor(v=0.5)
    assert rose(slow, CFG, History(before, 0.65, scale=2.0), 0.4) == set()


def test_uniform_is_flat_without_the_distance_limit() -> None:
    assert uniform(frontal(6.0), CFG) and not flat(frontal(6.0), CFG)
    assert not uniform(corridor(), CFG)
