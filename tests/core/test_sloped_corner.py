"""``classify.slope_rad`` (direction.sloped_corner): a corner sharper than 90 degrees
read from the side walls' plane fits, where the outer pair turns the wrong way."""

from __future__ import annotations

import math

import pytest
from core.test_manoeuvre import SIDES

from tauframe.config.settings import Classify
from tauframe.core.direction import open_side_rule, sloped_corner
from tauframe.core.types import RoiReading, WallFit

OFF = Classify.model_validate({**SIDES})
ON = Classify.model_validate({**SIDES, "slope_rad": 0.3})


def wall(side: float, bearing: float) -> WallFit:
    """A fit whose wall is on ``side`` (+1 left) and vanishes at ``bearing`` (rad)."""
    b = -side  # left: b < 0
    return WallFit(a=b * math.tan(bearing), b=b)


def view(
    fl: tuple[float | None, WallFit | None],
    l: tuple[float | None, WallFit | None],  # noqa: E741
    c: float | None,
    r: tuple[float | None, WallFit | None],
    fr: tuple[float | None, WallFit | None],
) -> dict[str, RoiReading]:
    parts = {"fl": fl, "l": l, "c": (c, None), "r": r, "fr": fr}
    return {n: RoiReading(n, v, 0 if v is None else 20, w) for n, (v, w) in parts.items()}


# a 135 degree L to the left (quick form, skid-steer, realistic, seed 2, where the
# turn was classified): the left fits vanish right, the right wall runs along
SHARP_LEFT = view(
    (2.00, wall(1, -0.54)),
    (2.78, wall(1, -0.77)),
    3.47,
    (3.56, wall(-1, 0.20)),
    (2.42, wall(-1, 0.19)),
)


def mirror(readings: dict[str, RoiReading]) -> dict[str, RoiReading]:
    swap = {"fl": "fr", "l": "r", "c": "c", "r": "l", "fr": "fl"}
    out = {}
    for name, r in readings.items():
        w = None if r.wall is None else WallFit(a=r.wall.a, b=-r.wall.b)  # mirrored plane
        out[swap[name]] = RoiReading(swap[name], r.value, r.count, w)
    return out


def test_sloped_corner_turns_towards_the_wall_that_converges() -> None:
    assert sloped_corner(SHARP_LEFT, ON) == 1.0
    assert sloped_corner(mirror(SHARP_LEFT), ON) == -1.0
    # what chose before: the outer pair, the right reading farther -- the wrong way
    assert open_side_rule(SHARP_LEFT, OFF, None) == (-1.0, "outer_pair")
    assert open_side_rule(SHARP_LEFT, ON, None) == (1.0, "sloped_corner")
    assert open_side_rule(mirror(SHARP_LEFT), ON, None) == (-1.0, "sloped_corner")


def test_sloped_corner_is_off_by_default() -> None:
    assert OFF.slope_rad is None
    assert sloped_corner(SHARP_LEFT, OFF) is None


@pytest.mark.parametrize("yaw", [-0.4, 0.0, 0.3])
def test_sloped_corner_reads_parallel_walls_as_no_corner_whatever_the_yaw(yaw: float) -> None:
    # yawed in a corridor both walls vanish at the yaw's bearing: no slope between them
    corridor = view(
        (2.0, wall(1, yaw)), (3.0, wall(1, yaw)), 4.0, (3.0, wall(-1, yaw)), (2.0, wall(-1, yaw))
    )
    assert sloped_corner(corridor, ON) is None


def test_sloped_corner_needs_the_other_side_closed() -> None:
    # a 45 degree corner to the right shows the same left slope, but its right side looks
    # down the new leg, farther than the centre: the other rules decide
    right45 = view(
        (1.9, wall(1, -0.6)), (2.9, wall(1, -0.5)), 3.8, (6.5, wall(-1, 0.0)), (5.0, None)
    )
    assert sloped_corner(right45, ON) is None
    # nor where that outer ROI reads a wall farther than 1.25 x the sloped one and the centre
    far = dict(SHARP_LEFT, fr=RoiReading("fr", 4.5, 20, wall(-1, 0.19)))
    assert sloped_corner(far, ON) is None


def test_sloped_corner_reads_the_sloped_wall_across_the_centre_without_a_centre() -> None:
    # rendered, a 135 degree L to the left on the realistic texture, centred: the centre
    # ROI is empty and the right inner ROI sees the sloped wall across the image centre
    # (its fit puts that wall on the left); the outer pair turned right here
    realistic = view(
        (2.38, wall(1, -0.82)),
        (2.74, wall(1, -0.69)),
        None,
        (5.21, wall(1, -0.64)),
        (2.98, wall(-1, -0.08)),
    )
    assert open_side_rule(realistic, OFF, None) == (-1.0, "outer_pair")
    assert open_side_rule(realistic, ON, None) == (1.0, "sloped_corner")


def test_sloped_corner_takes_the_wall_that_deviates_more_as_the_sloped_one() -> None:
    # both walls converge ahead, the right one more: the right is the sloped one
    funnel = view(
        (2.6, wall(1, -0.2)), (2.9, wall(1, -0.2)), 3.8, (3.5, wall(-1, 0.5)), (1.9, wall(-1, 0.5))
    )
    assert sloped_corner(funnel, ON) == -1.0
    # unless the sloped side's outer ROI reads no nearer than the other's
    assert sloped_corner(dict(funnel, fr=RoiReading("fr", 2.7, 20, wall(-1, 0.5))), ON) is None
    # symmetric: no side to tell
    even = dict(funnel, fr=RoiReading("fr", 1.9, 20, wall(-1, 0.2)))
    assert sloped_corner(even, ON) is None
    # diverging walls (an opening-out ahead) are no sharp corner
    wide = view(
        (1.9, wall(1, 0.4)), (2.9, wall(1, 0.4)), 3.8, (3.5, wall(-1, -0.1)), (2.4, wall(-1, -0.1))
    )
    assert sloped_corner(wide, ON) is None
    # a slope under slope_rad is not read
    slight = view(
        (2.0, wall(1, -0.25)),
        (2.8, wall(1, -0.25)),
        3.5,
        (3.5, wall(-1, 0.0)),
        (2.4, wall(-1, 0.0)),
    )
    assert sloped_corner(slight, ON) is None  # 0.25 apart
    assert sloped_corner(slight, ON.model_copy(update={"slope_rad": 0.2})) == 1.0


def test_sloped_corner_reads_the_outer_rois_not_an_inner_one_on_the_wall_ahead() -> None:
    # a 90 degree L to the left on posters (quick form, unicycle, seed 2): the right
    # inner ROI fits the wall ahead at 0.89 rad on more features than the outer one
    # fits the right wall along the path; the count-weighted walls read a slope
    right_angle = view(
        (3.83, wall(1, 0.03)),
        (3.86, wall(1, 0.0)),
        3.8,
        (3.80, wall(-1, 0.89)),
        (3.11, wall(-1, 0.13)),
    )
    assert sloped_corner(right_angle, ON) is None
    # an outer ROI whose fit puts its wall on the other side gives no bearing of its own
    across = dict(right_angle, fr=RoiReading("fr", 3.11, 20, wall(1, -0.9)))
    assert sloped_corner(across, ON) is None


@pytest.mark.parametrize("yaw", [0.1, 0.2, 0.3, 0.4])
def test_sloped_corner_never_turns_the_other_way_when_yawed_at_the_closed_side(
    yaw: float,
) -> None:
    # a yaw adds to both bearings alike: yawed right (towards the closed right wall) by
    # half the slope or more, the right wall's bearing is the larger; the open side's
    # outer ROI still reads nearer, so the view is not read as a right corner
    shifted = {
        n: RoiReading(
            n,
            r.value,
            r.count,
            None if r.wall is None else wall(r.wall.side, r.wall.bearing + yaw),
        )
        for n, r in SHARP_LEFT.items()
    }
    assert sloped_corner(shifted, ON) in (None, 1.0)
    assert sloped_corner(mirror(shifted), ON) in (None, -1.0)
