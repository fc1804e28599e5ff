"""Collision along the swept path between frames (issue 14, item 1), and worlds the
robot cannot fit in, refused at load.

A wall across the corridor between two frames: at 1 frame/s and 2 m/s the end poses
(x = 4 and 6) are both 0.95 m clear of the wall at x = 5, so an end-pose test saw
nothing and the robot "reached" the goal behind the wall."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest
from tauframe.plugins.platforms.pybullet_sim.episode import Episode
from tauframe.plugins.platforms.pybullet_sim.platform import PybulletConfig, PybulletPlatform
from tauframe.plugins.platforms.pybullet_sim.swept import sweep
from tauframe.plugins.platforms.pybullet_sim.worlds import WorldConfig, build_world

from tauframe.cli import main
from tauframe.core.types import Command
from tauframe.errors import ConfigError

ROOT = Path(__file__).resolve().parents[3]
BLOCKED = """\
walls:
  - [-2, 1.5, 20, 1.5]
  - [-2, -1.5, 20, -1.5]
  - [5, -1.45, 5, 1.45]   # across the corridor, 5 m ahead
start: [0, 0, 0]
goal: [[10, 1.45], [10, -1.45]]
width_m: 2.9
"""


def world_file(tmp_path: Path, text: str = BLOCKED) -> Path:
    path = tmp_path / "blocked.yaml"
    path.write_text(text)
    return path


def platform(tmp_path: Path, model: str, fps: float, **kw: Any) -> PybulletPlatform:
    base: dict[str, Any] = {
        "world": {"file": str(world_file(tmp_path))},
        "robot": {"model": model, "jitter_offset_m": 0.0, "jitter_yaw_rad": 0.0},
        "camera": {"width": 80, "height": 60, "fps": fps},
        "renderer": "tiny",
        "cache_dir": str(tmp_path / "cache"),
        "max_time_s": 20.0,
        **kw,
    }
    return PybulletPlatform(PybulletConfig.model_validate(base))


def drive(plat: PybulletPlatform, v: float, u: float = 0.0) -> dict[str, Any]:
    with plat:
        for _ in plat.frames():
            plat.apply(Command(v, u))
    return dict(plat.metrics())


@pytest.mark.sim
@pytest.mark.parametrize("model", ["unicycle", "skid_steer"])
def test_sim_wall_between_two_frames_is_a_collision(tmp_path: Path, model: str) -> None:
    m = drive(platform(tmp_path, model, fps=1.0), 2.0)
    assert m["collided"] and not m["success"] and m["outcome"] == "collision", m
    assert m["min_wall_distance_m"] < 0.3
    assert m["sim_time_s"] <= 5.0  # ended at the frame whose step met the wall


@pytest.mark.sim
@pytest.mark.parametrize("model", ["unicycle", "skid_steer"])
def test_sim_huge_speed_at_15_hz_is_a_collision(tmp_path: Path, model: str) -> None:
    """v = 1000 m/s: the unicycle's first step ends 67 m ahead, past the wall, the
    goal and the corridor (the skid-steer's wheels cannot follow, but hit the wall)."""
    m = drive(platform(tmp_path, model, fps=15.0), 1000.0)
    assert m["collided"] and not m["success"], m


@pytest.mark.sim
def test_sim_arc_between_frames_is_swept_too(tmp_path: Path) -> None:
    """A turn whose arc bulges into the side wall while both end poses are clear."""
    # a circle of radius 1 m about (0, 1), a quarter per second: frames at (1, 1),
    # (0, 2), (-1, 1), ... each >= 0.45 m from a wall face, but the arc from (1, 1)
    # to (0, 2) crosses the wall at y = 1.5
    plat = platform(tmp_path, "unicycle", fps=1.0)
    m = drive(plat, math.pi / 2, math.pi / 2)
    assert m["collided"] and m["sim_time_s"] == 2.0, m


def test_episode_goal_behind_a_wall_is_not_a_success() -> None:
    """Both ends clear of every wall, the goal line crossed: the wall comes first."""
    world = build_world(WorldConfig(kind="corridor", width_m=3.0, length_m=4.0))
    ep = Episode(world, 0.3)
    ep.start(0.0, 0.0)
    # cut the corridor's left wall: from outside it, through it, to past the goal
    assert ep.move((3.0, 3.0), (4.5, 0.0), 1.0) == "collision"
    clear = Episode(world, 0.3)
    clear.start(0.0, 0.0)
    assert clear.move((3.0, 0.0), (4.5, 0.0), 1.0) == "goal"


def test_swept_distance_is_exact() -> None:
    world = build_world(WorldConfig(kind="corridor", width_m=2.0, length_m=10.0))
    # wall faces at y = +-1; a segment from y = 0.5 to 0.5 passes 0.5 m from the face
    s = sweep(world.slabs, [(1.0, 0.5), (3.0, 0.5)], 0.3)
    assert s.clearance == pytest.approx(0.5) and s.contact is None
    s = sweep(world.slabs, [(1.0, 0.0), (1.0, 0.9)], 0.3)
    # first within 0.3 m of the face at y = 1: at y = 0.7, i.e. 0.7 / 0.9 of the way
    assert s.contact == pytest.approx(0.7 / 0.9, abs=1e-6)
    assert s.clearance == pytest.approx(0.1)


# --- worlds the robot does not fit in: refused at load, validate included ------------


def test_sim_corridor_narrower_than_the_robot_is_refused() -> None:
    cfg = PybulletConfig.model_validate({"world": {"width_m": 0.55}})
    with pytest.raises(ConfigError, match=r"platform.world.width_m: 0.55 m is narrower"):
        PybulletPlatform(cfg)


def test_sim_start_inside_a_wall_is_refused(tmp_path: Path) -> None:
    path = world_file(tmp_path, BLOCKED.replace("start: [0, 0, 0]", "start: [5, 0, 0]"))
    cfg = PybulletConfig.model_validate({"world": {"file": str(path)}})
    match = r"blocked.yaml: start: the start pose \(5, .*\) is 0 m from a wall"
    with pytest.raises(ConfigError, match=match):
        PybulletPlatform(cfg)


def test_validate_opens_the_world_file_and_checks_the_fit(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    corridor = str(ROOT / "configs" / "corridor.yaml")
    missing = tmp_path / "missing.yaml"
    assert main(["validate", corridor, "--quiet", "--set", f"platform.world.file={missing}"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "missing.yaml: no such" in err, err
    assert main(["validate", corridor, "--quiet", "--set", "platform.world.width_m=0.55"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    assert "corridor.yaml: platform.world.width_m: 0.55 m is narrower" in err, err


@pytest.mark.sim
def test_sim_run_through_a_wall_at_1_fps_exits_0_with_collided(tmp_path: Path) -> None:
    """The issue's reproduction through ``tauframe run``: the summary says collided."""
    sets = [
        f"platform.world.file={world_file(tmp_path)}",
        "platform.camera.fps=1",
        # 3 m/s whatever the law (blind included): poses x = 0, 3, 6, 9, 12, none
        # within 0.95 m of the wall at x = 5; the end-pose test called this a success
        "controllers.balance.v=3",
        "supervisor.blind.speed=3",
        "supervisor.sense_act.enabled=false",
        "platform.renderer=tiny",
        "platform.camera.width=160",
        "platform.camera.height=120",
        f"platform.cache_dir={tmp_path / 'cache'}",
    ]
    args = ["run", str(ROOT / "configs" / "corridor.yaml"), "--out", str(tmp_path / "run")]
    assert main([*args, "--quiet", "--no-plots", *[a for s in sets for a in ("--set", s)]]) == 0
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["collided"] and not summary["success"], summary
