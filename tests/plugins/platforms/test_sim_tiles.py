"""Wall textures larger than a GL texture (issue 14, item 8): a 400 m corridor, a
400 m wall, 1000 px/m on a 30 m world are drawn as tiles of one texture; a wall
whose texture no memory holds (1e12 m) is one ConfigError line with the limit."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
from tauframe.plugins.platforms.pybullet_sim import scene as scene_module
from tauframe.plugins.platforms.pybullet_sim import tiles as tiles_module
from tauframe.plugins.platforms.pybullet_sim.platform import PybulletConfig, PybulletPlatform
from tauframe.plugins.platforms.pybullet_sim.textures import TextureConfig
from tauframe.plugins.platforms.pybullet_sim.tiles import (
    MAX_TEXTURE_PX,
    MAX_WALL_PX,
    check_textures,
    needs_tiles,
    tiles,
)
from tauframe.plugins.platforms.pybullet_sim.worlds import WorldConfig, build_world

from tauframe.errors import ConfigError


@pytest.mark.parametrize(
    ("width", "height", "limit"),
    [(40600, 250, 16384), (1000, 250, 256), (16384, 300, 16384), (2600, 40000, 16384), (8, 2, 4)],
)
def test_tiles_cover_the_texture_within_the_limit(width: int, height: int, limit: int) -> None:
    grid = tiles(width, height, limit)
    covered = np.zeros((height, width), np.int32)
    for c0, c1, r0, r1 in grid:
        assert 0 < c1 - c0 <= limit and 0 < r1 - r0 <= limit
        assert c0 % 4 == 0 and c1 % 4 == 0  # each tile uploads intact (rows of 4 bytes)
        covered[r0:r1, c0:c1] += 1
    assert (covered == 1).all()  # every pixel in exactly one tile
    assert len(grid) == 1 if max(width, height) <= limit else len(grid) > 1


def test_what_needs_tiles_and_what_is_refused() -> None:
    cfg = TextureConfig()
    assert not needs_tiles(build_world(WorldConfig(length_m=20.0)), cfg)
    for world in (WorldConfig(length_m=400.0), WorldConfig(wall_height_m=400.0)):
        assert needs_tiles(build_world(world), cfg)
        check_textures(build_world(world), cfg, world)  # tiled, not refused
    assert needs_tiles(build_world(WorldConfig(length_m=30.0)), TextureConfig(px_per_m=1000))
    huge = WorldConfig(length_m=1e12)
    with pytest.raises(ConfigError, match=rf"platform.world .*at most {MAX_WALL_PX} px a wall"):
        check_textures(build_world(huge), cfg, huge)


def test_a_huge_wall_in_a_world_file_fails_validate_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from tauframe.cli import main

    world = tmp_path / "w.yaml"
    world.write_text("walls:\n  - [0, 2, 1.0e12, 2]\nstart: [1, 0, 0]\ngoal: [[5, 1], [5, -1]]\n")
    cfg = tmp_path / "c.yaml"
    cfg.write_text(f"platform: {{type: pybullet, world: {{file: {world}}}}}\n")
    assert main(["validate", str(cfg)]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert f"{world}: walls.0: wall 0 is 1e+12 m" in line and str(MAX_WALL_PX) in line, line


def first_frame(tmp_path: Path, world: dict[str, float]) -> np.ndarray:
    cfg = PybulletConfig.model_validate(
        {"world": world, "renderer": "tiny", "cache_dir": str(tmp_path)}
    )
    with PybulletPlatform(cfg) as plat:
        image: np.ndarray = next(plat.frames()).image
        assert plat.facts()["texturing"] == "uv"
    return image


@pytest.mark.sim
def test_a_tiled_wall_looks_like_the_untiled_one(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The same corridor with tiles forced (a 128 px limit: 21 x 2 tiles a wall)
    renders the picture it renders whole."""
    world = {"kind": "corridor", "length_m": 20.0}
    whole = first_frame(tmp_path / "whole", world)
    monkeypatch.setattr(tiles_module, "MAX_TEXTURE_PX", 128)
    monkeypatch.setattr(scene_module, "MAX_TEXTURE_PX", 128)
    tiled = first_frame(tmp_path / "tiled", world)
    assert len(list((tmp_path / "tiled").rglob("wall0_tile*.png"))) > 20
    diff = np.abs(whole.astype(np.int16) - tiled.astype(np.int16))
    assert diff.mean() < 1.0 and (diff > 40).mean() < 0.01, (diff.mean(), (diff > 40).mean())
    fast = cv2.FastFeatureDetector_create(threshold=20)
    a, b = len(fast.detect(whole, None)), len(fast.detect(tiled, None))
    assert a > 20 and abs(a - b) < 0.1 * a, (a, b)


@pytest.mark.sim
@pytest.mark.slow
def test_a_400_m_corridor_runs(tmp_path: Path) -> None:
    """40 600 px of wall texture a side (past GL's 16 384 and OpenCV's 32 767)."""
    assert MAX_TEXTURE_PX < 40600
    image = first_frame(tmp_path, {"kind": "corridor", "length_m": 400.0})
    corners = cv2.FastFeatureDetector_create(threshold=20).detect(image, None)
    xs = np.array([k.pt[0] for k in corners])
    assert (xs < 100).sum() > 10 and (xs > 220).sum() > 10  # both walls textured
