"""The classification cues on rendered frames: configs/navigate.yaml's perception,
driven straight at 1 m/s (no steering) down a straight corridor and into the
corner of an L. The frontal-wall cue (flat) and the tau trend (approach) must
fire before the wall ahead of the L, and never in the straight corridor."""

from __future__ import annotations

import itertools
from pathlib import Path
from typing import Any

import pytest

from tauframe.config.loader import read_yaml
from tauframe.config.model import validate
from tauframe.config.overrides import apply_overrides
from tauframe.core.classify import History, approach, average_readings, flat
from tauframe.core.pipeline import Pipeline
from tauframe.core.types import Command, Readings
from tauframe.extend.registry import Registry

pytestmark = [pytest.mark.sim, pytest.mark.slow]
ROOT = Path(__file__).resolve().parents[3]
SENSE, PERIOD, DISCARD = 0.4, 0.65, 0.25


def windows(
    registry: Registry, tmp_path: Path, sets: list[str], seconds: float
) -> tuple[Any, list[tuple[float, Readings, float]]]:
    """(classify config, [(t, sense-window average, x at its end)]) for a straight drive."""
    data = read_yaml(ROOT / "configs" / "navigate.yaml")
    base = [
        "platform.robot.jitter_offset_m=0",
        "platform.robot.jitter_yaw_rad=0",
        "platform.seed=5",
        f"platform.cache_dir={tmp_path}",
    ]
    config: Any = validate(apply_overrides(data, base + sets, "test"), registry, "navigate")
    pipeline = Pipeline(config, registry)
    frames: list[tuple[float, Readings, float]] = []
    with pipeline.platform as platform:
        for frame in platform.frames():
            assert frame.truth is not None and frame.truth.x is not None
            frames.append((frame.t, pipeline.perceive(frame).readings, frame.truth.x))
            platform.apply(Command(1.0, 0.0))
            if frame.t >= seconds:
                break
    out = []
    for k in range(int(seconds // PERIOD)):
        t0 = k * PERIOD
        kept = [r for t, r, _ in frames if t0 + DISCARD * SENSE <= t < t0 + SENSE]
        x = next(x for t, _, x in frames if t >= t0 + SENSE)
        out.append((t0 + SENSE, average_readings(kept), x))
    return pipeline.supervisor.config.classify, out


def test_sim_wall_ahead_cues_fire_at_the_corner_only(registry: Registry, tmp_path: Path) -> None:
    cfg, corridor = windows(registry, tmp_path, ["platform.world.kind=corridor"], 8.0)
    trend = cfg.model_copy(update={"approach_rate": 0.8})
    assert not any(flat(r, cfg) for _, r, _ in corridor)
    assert not any(
        approach(b[1], trend, History(a[1], b[0] - a[0])) for a, b in itertools.pairwise(corridor)
    )

    # the L's end wall is at x = 10 + 1.925; the robot is stopped by nothing here
    cfg, corner = windows(registry, tmp_path, ["platform.world.kind=L"], 10.5)
    far = [r for _, r, x in corner if x < 11.925 - 5.0]
    near = [(r, x) for _, r, x in corner if 11.925 - 3.8 <= x <= 11.925 - 1.5]
    assert len(near) >= 3 and not any(flat(r, cfg) for r in far)
    assert all(flat(r, cfg) for r, _ in near)
    falling = [
        approach(b[1], trend, History(a[1], b[0] - a[0]))
        for a, b in itertools.pairwise(corner)
        if 11.925 - 3.8 <= b[2] <= 11.925 - 1.5
    ]
    assert sum(falling) >= len(falling) - 1


@pytest.mark.parametrize(
    ("sets", "way"),
    [
        (["platform.world.turn_deg=135"], 1.0),
        (["platform.world.turn_deg=135", "platform.world.turn=right"], -1.0),
        ([], 1.0),  # a 90 degree L: the rule must leave it to the others
    ],
    ids=["135-left", "135-right", "90-left"],
)
def test_sim_open_side_at_sharp_corners_turns_towards_the_nearer_side(
    registry: Registry, tmp_path: Path, sets: list[str], way: float
) -> None:
    """Past 90 degrees the corner's outer wall comes back towards the robot on the open
    side: that side reads nearer, and "towards the larger taus" turned the wrong way
    (41 of 44 decisions at 135 degrees, issue 12). At the first window the supervisor
    would class "turn", the direction is the corner's."""
    from tauframe.core.classify import classify
    from tauframe.core.direction import open_side, sharp_corner

    cfg, views = windows(registry, tmp_path, ["platform.world.kind=L", *sets], 11.0)
    first = next(r for _, r, _ in views if classify(r, cfg) == "turn")
    assert open_side(first, cfg, None) == way
    if "platform.world.turn_deg=135" in sets:
        assert sharp_corner(first, cfg) == way
    else:
        assert sharp_corner(first, cfg) is None


def test_sim_fitted_crossing_is_the_centre_s_tau_and_never_in_a_corridor(
    registry: Registry, tmp_path: Path
) -> None:
    """``wallfit.crossing_time``: the side ROIs' plane fits extrapolated to the image
    centre give the time to the wall across the way; where the centre ROI reads that
    wall too, the two agree, and a straight corridor's walls never cross the heading."""
    from tauframe.core.wallfit import crossing_time

    _, corridor = windows(registry, tmp_path, ["platform.world.kind=corridor"], 8.0)
    assert all(crossing_time(r) is None for _, r, _ in corridor)
    _, corner = windows(
        registry, tmp_path, ["platform.world.kind=L", "platform.world.turn_deg=135"], 11.0
    )
    both = [
        (c, ahead)
        for _, r, _ in corner
        if (c := r["c"].value) is not None and c < 7.0 and (ahead := crossing_time(r)) is not None
    ]
    assert len(both) >= 4
    assert all(abs(ahead - c) <= 0.1 * c for c, ahead in both)


@pytest.mark.parametrize("turn", ["left", "right"])
def test_sim_fit_ahead_and_along_wall_take_a_sharp_corner_without_the_centre(
    registry: Registry, tmp_path: Path, turn: str
) -> None:
    """On the realistic texture the centre ROI is empty most of the way into a 135
    degree corner: the fitted crossing classes the turn where the other cues read a
    corridor, and the wall along the path on the closed side gives the corner's way."""
    from tauframe.core.classify import classify
    from tauframe.core.direction import along_wall

    sets = ["platform.world.kind=L", "platform.world.turn_deg=135", f"platform.world.turn={turn}"]
    cfg, views = windows(registry, tmp_path, [*sets, "platform.texture.kind=realistic"], 11.0)
    assert cfg.fit_ahead  # navigate.yaml's
    plain = cfg.model_copy(update={"fit_ahead": False})
    way = 1.0 if turn == "left" else -1.0
    before = [r for _, r, x in views if x < 10.5]
    assert not any(classify(r, cfg) == "turn" for _, r, x in views if x < 7.5)
    gained = [r for r in before if classify(r, cfg) == "turn" and classify(r, plain) != "turn"]
    assert gained, "the fitted crossing classed no turn the other cues missed"
    turns = [r for r in before if classify(r, cfg) == "turn"]
    assert all(along_wall(r, cfg) in (way, None) for r in turns)
    assert sum(along_wall(r, cfg) == way for r in turns) >= 2
