"""``commit.free_level`` on rendered frames: navigate.yaml's perception driven
straight at a T junction's far wall, the heading yawed 0.23 rad right (the yaw that
off-centre starts still had at the quick form's Ts). The wall-ahead fits must give the
yaw, the raw mirrored taus must read "more room on the right" (what sent the robot
into the branch not asked), and the levelled ones must not."""

from __future__ import annotations

import statistics
from pathlib import Path
from typing import Any

import pytest

from tauframe.config.loader import read_yaml
from tauframe.config.model import validate
from tauframe.config.overrides import apply_overrides
from tauframe.core.direction import pair_sums
from tauframe.core.manoeuvre import free_score
from tauframe.core.pipeline import Pipeline
from tauframe.core.types import Command
from tauframe.core.wallfit import yaw_to_wall_ahead
from tauframe.extend.registry import Registry

pytestmark = [pytest.mark.sim, pytest.mark.slow]
ROOT = Path(__file__).resolve().parents[3]
YAW = -0.23


@pytest.mark.parametrize("texture", ["bernoulli", "realistic"])
def test_sim_free_level_cancels_the_yaw_at_a_t(
    registry: Registry, tmp_path: Path, texture: str
) -> None:
    data = read_yaml(ROOT / "configs" / "navigate.yaml")
    sets = [
        "platform.world.kind=T",
        "platform.world.segments_m=[3.0, 8.0]",  # the far wall 4.9 m ahead at the start
        f"platform.robot.start_yaw_rad={YAW}",
        "platform.robot.jitter_offset_m=0",
        "platform.robot.jitter_yaw_rad=0",
        "platform.seed=3",
        "supervisor.commit.prefer=left",
        f"platform.texture.kind={texture}",
        f"platform.cache_dir={tmp_path}",
    ]
    config: Any = validate(apply_overrides(data, sets, "test"), registry, "navigate")
    pipeline = Pipeline(config, registry)
    sup = pipeline.supervisor.config  # ROI names filled in from the layout
    errors: list[float] = []
    raw: list[float] = []
    levelled: list[float] = []
    unbounded: list[float] = []  # pair_sums levelled alone, without the bound
    with pipeline.platform as platform:
        for frame in platform.frames():
            assert frame.truth is not None and frame.truth.yaw is not None
            readings = pipeline.perceive(frame).readings
            psi = yaw_to_wall_ahead(readings)
            if psi is not None and frame.t >= 0.3:
                errors.append(abs(psi - frame.truth.yaw))
                raw.append(free_score(readings, sup))
                levelled.append(free_score(readings, sup, level=True))
                score, total = pair_sums(readings, sup.classify, psi)
                unbounded.append(score / total if total > 0.0 else 0.0)
            platform.apply(Command(0.8, 0.0))
            if frame.t >= 1.5:
                break
    assert len(errors) >= 10
    # measured (median): yaw error 0.020 (bernoulli), 0.066 (realistic); raw -0.105,
    # -0.115; levelled alone within 0.03 of 0 on both
    assert statistics.median(errors) <= 0.1
    assert statistics.median(raw) <= -0.09  # the yaw alone: "more room on the right"
    assert statistics.median([abs(x) for x in unbounded]) <= 0.05
    assert abs(statistics.median(levelled)) < 0.09  # levelled: a T, prefer decides
