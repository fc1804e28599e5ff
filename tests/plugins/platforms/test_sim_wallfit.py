"""The plane fit (tauframe.core.wallfit) on rendered frames: configs/navigate.yaml's
perception, driven straight (no steering) along a 3.0 m corridor from a start
0.3 m right of centre and yawed 0.3 rad at the left wall. Each ROI's fit must put its
wall on the true side and vanish along the corridor; and the first command of the
full pipeline, started yawed at a lone left wall, must turn away from it."""

from __future__ import annotations

import csv
import statistics
from pathlib import Path
from typing import Any

import pytest

from tauframe.cli import main
from tauframe.config.loader import read_yaml
from tauframe.config.model import validate
from tauframe.config.overrides import apply_overrides
from tauframe.core.pipeline import Pipeline
from tauframe.core.types import Command
from tauframe.extend.registry import Registry

pytestmark = [pytest.mark.sim, pytest.mark.slow]
ROOT = Path(__file__).resolve().parents[3]
YAWED = [
    "platform.world.width_m=3.0",
    "platform.robot.start_offset_m=0.9",
    "platform.robot.start_yaw_rad=0.3",
    "platform.robot.jitter_offset_m=0",
    "platform.robot.jitter_yaw_rad=0",
    "platform.seed=7",
]
# not r: yawed 0.3 rad left, the corridor vanishes 0.3 rad right, inside r, which sees
# both walls' far parts there (1/tau is V-shaped across it; one plane does not fit)
SIDE = {"fl": 1.0, "l": 1.0, "fr": -1.0}


@pytest.mark.parametrize("texture", ["bernoulli", "posters"])
def test_sim_wallfit_side_and_bearing_per_roi(
    registry: Registry, tmp_path: Path, texture: str
) -> None:
    data = read_yaml(ROOT / "configs" / "navigate.yaml")
    sets = [*YAWED, f"platform.texture.kind={texture}", f"platform.cache_dir={tmp_path}"]
    sets.append("platform.robot.start_offset_m=-0.3")  # 1.5 m of room to the left wall
    config: Any = validate(apply_overrides(data, sets, "test"), registry, "navigate")
    pipeline = Pipeline(config, registry)
    right: list[bool] = []
    error: list[float] = []
    with pipeline.platform as platform:
        for frame in platform.frames():
            assert frame.truth is not None and frame.truth.yaw is not None
            for name, r in pipeline.perceive(frame).readings.items():
                if r.wall is not None and name in SIDE:
                    right.append(r.wall.side == SIDE[name])
                    error.append(abs(r.wall.bearing + frame.truth.yaw))  # corridor: yaw 0
            platform.apply(Command(0.8, 0.0))
            if frame.t >= 4.0:
                break
    assert len(right) >= 100
    assert sum(right) / len(right) >= 0.9  # measured: 1.00 on both (167 and 130 fits)
    # measured (median): 0.030 (bernoulli), 0.047 (posters, though 0.2-0.3 on fl and
    # l alone, whose features bunch on a few posters)
    assert statistics.median(error) <= (0.06 if texture == "bernoulli" else 0.10)


def test_sim_wallfit_yawed_at_a_lone_wall_turns_away(tmp_path: Path) -> None:
    out = tmp_path / "run"
    sets = [*YAWED, "platform.world.kind=single_wall", "platform.world.wall_side=left"]
    sets += ["platform.texture.kind=posters", "platform.max_time_s=2", "platform.seed=6105"]
    argv = ["run", str(ROOT / "configs" / "navigate.yaml"), "--out", str(out), "--quiet"]
    assert main([*argv, *(a for s in sets for a in ("--set", s)), "--no-plots"]) == 0
    rows = list(csv.DictReader((out / "frames.csv").open()))
    acts = [r for r in rows if r["phase"] == "act"]
    assert acts, "no act phase in 2 s"
    first = acts[0]
    assert first["env"] == "wall_left"  # features only right of centre: the left wall
    assert float(first["u"]) < -0.2  # turned right, away from it
