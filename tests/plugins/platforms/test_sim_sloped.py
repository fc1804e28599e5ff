"""``classify.slope_rad`` (direction.sloped_corner) on rendered frames: driven straight
at 1 m/s into Ls of 45, 90 and 135 degrees either way, it reads the 135 degree
corners, and never any corner the wrong way (at the 90 degree L to the left it also
reads one window, the corner's way)."""

from __future__ import annotations

from pathlib import Path

import pytest
from test_sim_cues import windows

from tauframe.core.classify import classify
from tauframe.core.direction import open_side_rule, sloped_corner
from tauframe.extend.registry import Registry

pytestmark = [pytest.mark.sim, pytest.mark.slow]


@pytest.mark.parametrize(
    ("sets", "way", "fires"),
    [
        (["platform.world.turn_deg=135"], 1.0, True),
        (["platform.world.turn_deg=135", "platform.world.turn=right"], -1.0, True),
        ([], 1.0, False),
        (["platform.world.turn=right"], -1.0, False),
        (["platform.world.turn_deg=45"], 1.0, False),
        (["platform.world.turn_deg=45", "platform.world.turn=right"], -1.0, False),
    ],
    ids=["135-left", "135-right", "90-left", "90-right", "45-left", "45-right"],
)
def test_sim_sloped_corner_reads_sharp_corners_and_never_the_wrong_way(
    registry: Registry, tmp_path: Path, sets: list[str], way: float, fires: bool
) -> None:
    """On the realistic texture, where the centre ROI is often empty and the outer pair
    turned the wrong way at a centred 135 degree L (x = 8.9 and 10.2 m, both ways)."""
    texture = ["platform.texture.kind=realistic", "platform.world.kind=L"]
    cfg, views = windows(registry, tmp_path, [*texture, *sets], 11.0)
    on = cfg.model_copy(update={"slope_rad": 0.3})
    turns = [r for _, r, _ in views if classify(r, cfg) == "turn"]
    assert len(turns) >= 2  # the corner was classified: there is something to read
    read = [sloped_corner(r, on) for r in turns]
    assert -way not in read  # never the wrong way
    if fires:
        assert read.count(way) >= 2
        # where it reads, the direction rules take it before the outer pair
        assert all(
            open_side_rule(r, on, None)[0] == way for r, s in zip(turns, read, strict=True) if s
        )
    else:
        assert read.count(way) <= 1  # the shape is a sharp corner's, not a right angle's
