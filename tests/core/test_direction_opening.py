"""``direction.through_opening``: one outer ROI empty, the other reading about as far
as the centre, looks through the opening (Z world, skid-steer, realistic, seed 4000:
fl empty, fr 4.11 s against the centre's 3.82 s; the rules turned left into the
closed side)."""

from __future__ import annotations

from core.test_manoeuvre import rd

from tauframe.config.settings import Classify
from tauframe.core.direction import open_side, through_opening

CFG = Classify.model_validate({"left": ["l", "fl"], "right": ["r", "fr"], "centre": "c"})


def test_through_opening_the_outer_roi_that_reads_as_far_as_the_centre() -> None:
    view = rd(None, 4.01, 3.82, 4.09, 4.11)  # fl, l, c, r, fr
    assert through_opening(view, CFG) == -1.0
    assert open_side(view, CFG, None) == -1.0
    mirrored = rd(4.11, 4.09, 3.82, 4.01, None)
    assert open_side(mirrored, CFG, None) == 1.0


def test_through_opening_silent_on_a_side_wall_or_a_view_mid_turn() -> None:
    side_wall = rd(None, 4.01, 3.82, 4.09, 2.6)  # fr nearer than the centre: its wall
    assert through_opening(side_wall, CFG) is None
    assert open_side(side_wall, CFG, None) == 1.0  # the other rules (NEARER: 4.01 / 2.6)
    # an S's second corner (skid-steer, bernoulli, seed 6104): fl at 0.96 x the centre
    # was its wall, fr empty the opening (tests/core/test_wrong_way.py)
    assert through_opening(rd(None, 4.01, 3.82, 4.09, 0.96 * 3.82), CFG) is None
    assert through_opening(rd(None, 4.01, 3.82, 4.09, 1.01 * 3.82), CFG) == -1.0
    assert through_opening(rd(None, 4.01, 3.82, 4.09, 1.9 * 3.82), CFG) == -1.0
    mid_turn = rd(None, 4.01, 3.82, 4.09, 2.1 * 3.82)  # more than twice the centre
    assert through_opening(mid_turn, CFG) is None
    both = rd(4.2, 4.01, 3.82, 4.09, 4.11)  # both outer ROIs read: the pair rules decide
    assert through_opening(both, CFG) is None
    no_centre = rd(None, 4.01, None, 4.09, 4.11)
    assert through_opening(no_centre, CFG) is None
    inner_empty = rd(None, 4.01, 3.82, None, 4.11)  # the inner pair incomplete
    assert through_opening(inner_empty, CFG) is None


def test_through_opening_comes_before_the_pairs() -> None:
    # the inner pair says left (l 4.6 against r 4.0, 7 % of the sum), fr looks through
    view = rd(None, 4.6, 3.8, 4.0, 4.0)
    assert through_opening(view, CFG) == -1.0
    assert open_side(view, CFG, None) == -1.0
    assert open_side(rd(None, 4.6, 3.8, 4.0, 2.5), CFG, None) == 1.0  # fr: a side wall
