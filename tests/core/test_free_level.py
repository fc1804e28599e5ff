"""``commit.free_level``: a T met with the heading yawed reads farther on the side it
is yawed towards; with a branch asked, the free margin reads the taus levelled for
that yaw (docs/control.md, "Levelled for the yaw"; docs/robustness.md, "A T met
yawed")."""

from __future__ import annotations

import math

import pytest

from tauframe.config.settings import SupervisorConfig
from tauframe.core.direction import pair_sums
from tauframe.core.manoeuvre import choose_direction_rule, free_score
from tauframe.core.types import RoiReading, WallFit
from tauframe.core.wallfit import yaw_to_wall_ahead

SIDES = {"left": ["l", "fl"], "right": ["r", "fr"], "centre": "c"}
#: the normalised image x of paper5's ROI centres (-tan of 35.4 and 17.5 degrees)
XN = {"fl": -0.711, "l": -0.315, "c": 0.0, "r": 0.315, "fr": 0.711}
OPENED = {"left": 4.0, "right": 4.5}  # both sides' walls ended within tie_s: a T


def wall_ahead(
    psi: float, d: float = 3.5, beyond: dict[str, float] | None = None
) -> dict[str, RoiReading]:
    """Readings of a wall square to the corridor ``d`` s ahead (at 1 m/s) with the
    heading yawed ``psi`` (left positive): 1/tau = (cos psi + xn sin psi) / d, each ROI
    fitting that plane; ``beyond`` replaces a ROI's tau (room seen past the wall) and
    its fit with one of a wall along the path."""
    out = {}
    for name, xn in XN.items():
        a, b = math.cos(psi) / d, math.sin(psi) / d
        tau = 1.0 / (a + b * xn)
        fit = WallFit(a, b, xn)
        if beyond and name in beyond:
            tau, fit = beyond[name], WallFit(0.02, -0.3, xn)  # along the path, far
        out[name] = RoiReading(name, tau, 40, fit)
    return out


def config(prefer: str | None, level: bool) -> SupervisorConfig:
    commit = {"prefer": prefer, "free_margin": 0.09, "free_level": level}
    return SupervisorConfig.model_validate({"classify": SIDES, "commit": commit})


@pytest.mark.parametrize("psi", [-0.4, -0.23, -0.1, 0.0, 0.15, 0.35])
def test_yaw_to_wall_ahead_reads_the_yaw_of_a_square_wall(psi: float) -> None:
    assert yaw_to_wall_ahead(wall_ahead(psi)) == pytest.approx(psi, abs=1e-9)


def test_yaw_to_wall_ahead_needs_a_fit_across_the_way() -> None:
    along = {n: RoiReading(n, 4.0, 40, WallFit(0.05, -0.4, x)) for n, x in XN.items()}
    assert yaw_to_wall_ahead(along) is None  # walls along the path: no wall ahead
    assert yaw_to_wall_ahead({n: RoiReading(n, 4.0, 40) for n in XN}) is None


def test_pair_sums_levelled_cancel_the_yaw_and_keep_the_room() -> None:
    yawed = wall_ahead(-0.23)
    score, total = pair_sums(yawed, config(None, False).classify)
    assert score / total < -0.09  # raw: "more room on the right", the yaw's doing
    score, total = pair_sums(yawed, config(None, False).classify, -0.23)
    assert abs(score / total) < 1e-9
    # a new leg seen through the right outer ROI stays clearly farther, levelled
    opening = wall_ahead(-0.23, beyond={"fr": 9.0})
    score, total = pair_sums(opening, config(None, False).classify, -0.23)
    assert score / total < -0.09


def test_pair_sums_levelled_take_the_mirror_x_for_a_roi_without_a_fit() -> None:
    yawed = wall_ahead(-0.23)
    yawed["fr"] = RoiReading("fr", yawed["fr"].value, 40, None)
    score, total = pair_sums(yawed, config(None, False).classify, -0.23)
    assert abs(score / total) < 1e-9
    assert total == pytest.approx(4 * 3.5)  # both pairs levelled to the wall's 3.5 s
    bare = {n: RoiReading(n, r.value, 40, None) for n, r in yawed.items()}
    assert pair_sums(bare, config(None, False).classify, -0.23) == (0.0, 0.0)


def test_a_t_met_yawed_keeps_the_branch_asked_with_free_level() -> None:
    yawed = wall_ahead(-0.23)  # yawed right at the T's far wall
    assert choose_direction_rule(5.0, OPENED, None, yawed, None, config("left", False)) == (
        -1.0,
        "tie_free_margin",
    )
    assert choose_direction_rule(5.0, OPENED, None, yawed, None, config("left", True)) == (
        1.0,
        "tie_prefer",
    )
    # room past the wall on one side still overrules the branch asked
    opening = wall_ahead(-0.23, beyond={"fr": 9.0})
    d, rule = choose_direction_rule(5.0, OPENED, None, opening, None, config("left", True))
    assert (d, rule) == (-1.0, "tie_free_margin")


def test_free_level_is_off_without_a_branch_asked() -> None:
    """No prefer: the yaw towards a side is the balancing law's answer to its opening
    (the S, U and Z ties it chose right), so the score is read as it is."""
    yawed = wall_ahead(-0.23)
    for level in (False, True):
        d, rule = choose_direction_rule(5.0, OPENED, None, yawed, None, config(None, level))
        assert (d, rule) == (-1.0, "tie_free_margin")
    assert free_score(yawed, config("left", True), level=True) == pytest.approx(0.0, abs=1e-9)
