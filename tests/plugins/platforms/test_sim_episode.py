"""The pybullet platform as the pipeline sees it: clock, commands, truth, episode end,
and a short closed-loop corridor run through Pipeline and RunLog."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from tauframe.plugins.platforms.pybullet_sim.platform import PybulletConfig, PybulletPlatform
from tauframe.plugins.platforms.pybullet_sim.robot import unicycle_step

from tauframe.config.model import dump, validate
from tauframe.core.pipeline import Pipeline
from tauframe.core.types import Command
from tauframe.extend.registry import Registry
from tauframe.io.runlog import RunLog

pytestmark = pytest.mark.sim
ROOT = Path(__file__).resolve().parents[3]


def platform(tmp_path: Path, **kw: Any) -> PybulletPlatform:
    """A small world (a box 4.5 m ahead) and no start jitter unless asked."""
    base: dict[str, Any] = {
        "world": {
            "kind": "open_box",
            "box_m": [1.0, 4.0],
            "box_at": [5.0, 0.0],
            "length_m": 3.0,
            "hall_m": None,
        },
        "robot": {"jitter_offset_m": 0.0, "jitter_yaw_rad": 0.0},
        "camera": {"width": 160, "height": 120, "fps": 10},
        "renderer": "tiny",
        "cache_dir": str(tmp_path),
    }
    for key, value in kw.items():
        if isinstance(value, dict):
            base[key] = {**base.get(key, {}), **value}
        else:
            base[key] = value
    return PybulletPlatform(PybulletConfig.model_validate(base))


def test_sim_platform_must_be_entered(tmp_path: Path) -> None:
    with pytest.raises(RuntimeError, match=r"must be entered"):
        next(platform(tmp_path).frames())


def test_sim_clock_commands_and_truth(tmp_path: Path) -> None:
    """t = k / fps; apply() drives the next interval; a frame's omega and v_forward
    describe the interval that ended at it."""
    plat = platform(tmp_path, robot={"start_yaw_rad": 0.1})
    commands = [(0.5, 0.0), (0.5, 0.3), (0.2, -0.4), (0.0, 0.0)]
    with plat:
        frames = plat.frames()
        f0 = next(frames)
        assert f0.t == 0.0 and f0.index == 0
        assert f0.truth is not None and f0.truth.v_forward == 0.0
        assert np.allclose(f0.omega, 0.0)
        assert f0.image.dtype == np.uint8 and f0.image.shape == (120, 160)
        pose = (0.0, 0.0, 0.1)
        for k, (v, u) in enumerate(commands, start=1):
            plat.apply(Command(v, u))
            f = next(frames)
            pose = unicycle_step(*pose, v, u, 0.1)
            truth: Any = f.truth
            assert f.t == pytest.approx(k / 10) and f.index == k
            assert (truth.x, truth.y, truth.yaw) == pytest.approx(pose, abs=1e-12)
            assert truth.v_forward == pytest.approx(v)
            assert truth.yaw_rate == pytest.approx(u) and truth.speed == pytest.approx(v)
            assert np.allclose(f.omega, [0.0, -u, 0.0])
            assert truth.depth.shape == (120, 160)


def test_sim_true_tau_is_the_geometric_time_to_transit(tmp_path: Path) -> None:
    """Driving straight at a wall, Z / v at the image centre falls by exactly the
    elapsed time, and equals (distance to the wall) / speed."""
    plat = platform(tmp_path, camera={"forward_m": 0.25})
    with plat:
        frames = plat.frames()
        next(frames)
        taus = []
        for _ in range(10):
            plat.apply(Command(0.8, 0.0))
            f: Any = next(frames)
            taus.append(f.truth.depth[60, 80] / f.truth.v_forward)
            face = 4.5  # the box's near face
            assert taus[-1] == pytest.approx((face - 0.25 - f.truth.x) / 0.8, abs=2e-3)
        assert np.allclose(np.diff(taus), -0.1, atol=2e-3)


def test_sim_pitched_camera_truth(tmp_path: Path) -> None:
    pitch = 0.2
    plat = platform(tmp_path, camera={"pitch_rad": pitch, "forward_m": 0.0})
    with plat:
        frames = plat.frames()
        next(frames)
        plat.apply(Command(1.0, 0.5))
        f: Any = next(frames)
    assert f.truth.v_forward == pytest.approx(math.cos(pitch))
    assert np.allclose(f.omega, [0.0, -0.5 * math.cos(pitch), -0.5 * math.sin(pitch)])
    T = f.truth.T_world_cam
    assert T[:3, 2] @ np.array([0.0, 0.0, 1.0]) == pytest.approx(-math.sin(pitch))


def test_sim_collision_ends_the_episode(tmp_path: Path) -> None:
    plat = platform(tmp_path, max_time_s=20.0, world={"length_m": 10.0})
    n = 0
    with plat:
        for _ in plat.frames():
            plat.apply(Command(1.0, 0.0))
            n += 1
    m = plat.metrics()
    assert m["collided"] and not m["success"] and m["outcome"] == "collision"
    # the box's face is 4.5 m ahead: stopped within one step of reaching radius 0.3 m
    assert m["path_length_m"] == pytest.approx(4.2, abs=0.1)
    assert m["min_wall_distance_m"] < 0.3 + 1e-4  # (rounded to 0.1 mm in the summary)
    assert n == pytest.approx(42, abs=1)


def test_sim_goal_and_timeout(tmp_path: Path) -> None:
    plat = platform(tmp_path, world={"box_at": [50.0, 0.0]}, max_time_s=10.0)
    with plat:
        for _ in plat.frames():
            plat.apply(Command(1.0, 0.0))
    assert plat.metrics()["outcome"] == "goal" and plat.metrics()["success"]
    assert plat.metrics()["sim_time_s"] == pytest.approx(3.0)  # on the line counts
    slow = platform(tmp_path, world={"box_at": [50.0, 0.0]}, max_time_s=1.0)
    with slow:
        for _ in slow.frames():
            slow.apply(Command(0.1, 0.0))
    m = slow.metrics()
    assert m["outcome"] == "timeout" and not m["success"] and not m["collided"]
    assert m["sim_time_s"] == pytest.approx(1.0)


def test_sim_segmentation_and_noise(tmp_path: Path) -> None:
    plain = platform(tmp_path, segmentation=True)
    noisy = platform(tmp_path, camera={"noise_std": 8.0})
    with plain:
        a: Any = next(plain.frames())
        walls = set(plain._scene.wall_bodies)  # type: ignore[union-attr]
    with noisy:
        b: Any = next(noisy.frames())
    seg = a.truth.segmentation
    assert seg is not None and seg.shape == (120, 160)
    assert seg[60, 80] in walls
    assert b.truth.segmentation is None
    diff = b.image.astype(float) - a.image.astype(float)
    unclipped = (a.image > 40) & (a.image < 215)
    assert 7.0 < diff[unclipped].std() < 9.0 and abs(diff[unclipped].mean()) < 0.5


def test_sim_config_errors_are_one_line(registry: Registry) -> None:
    from tauframe.errors import ConfigError

    with pytest.raises(ConfigError, match=r"platform.world.kind"):
        validate({"platform": {"type": "pybullet", "world": {"kind": "maze"}}}, registry, "c.yaml")
    with pytest.raises(ConfigError, match=r"platform.camera.fps"):
        validate({"platform": {"type": "pybullet", "camera": {"fps": 0}}}, registry, "c.yaml")


def test_sim_short_corridor_episode_makes_progress(registry: Registry, tmp_path: Path) -> None:
    """configs/corridor.yaml, shortened to 4 m: reaches the goal without collision and
    writes a run directory whose summary carries the episode metrics and the walls."""
    from tauframe.config.loader import read_yaml
    from tauframe.config.overrides import apply_overrides

    data = read_yaml(ROOT / "configs" / "corridor.yaml")
    sets = ["platform.world.length_m=4.0", f"platform.cache_dir={tmp_path / 'cache'}"]
    config: Any = validate(apply_overrides(data, sets, "test"), registry, "corridor.yaml")
    pipeline = Pipeline(config, registry)
    out = tmp_path / "run"
    log = RunLog(out, dump(config), config.rois, config.run.flush_s)
    pipeline.run(log)
    platform = pipeline.platform
    summary = log.close(dict(platform.facts()), dict(platform.metrics()), config.seed)
    assert summary["success"] and not summary["collided"], summary
    assert summary["path_length_m"] > 3.9
    assert summary["min_wall_distance_m"] > 1.0
    assert summary["centering_rms_m"] < 0.3
    assert summary["tau_rel_error_median"] < 0.1
    assert summary["renderer"] in ("egl", "tiny") and summary["sim_fps"] > 0
    assert summary["mean_speed_mps"] > 0.5
    written = json.loads((out / "summary.json").read_text())
    assert len(written["platform"]["walls"]) == 2 and written["platform"]["world"] == "corridor"
    header = (out / "frames.csv").read_text().splitlines()[0].split(",")
    assert {"x", "y", "yaw", "tau_true_fl", "tau_fl"} <= set(header)


@pytest.mark.sim
def test_sim_bad_cache_dir_is_a_user_error_and_closes_pybullet(tmp_path: Path) -> None:
    """__enter__ failing after connecting must close the client and name the field."""
    from tauframe.errors import UserError

    bad = platform(tmp_path, cache_dir=str(tmp_path / "file" / "cache"))
    (tmp_path / "file").write_text("not a folder")
    with pytest.raises(UserError, match=r"platform.cache_dir: .*cannot create the texture cache"):
        bad.__enter__()
    assert bad._conn is None
