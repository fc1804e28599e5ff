"""The texture cache is verified before use (issue 14, item 3): a damaged entry is
rebuilt, so the wall it belongs to is rendered textured, not blank."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from tauframe.plugins.platforms.pybullet_sim.meshes import slab_ok, write_slab
from tauframe.plugins.platforms.pybullet_sim.platform import PybulletConfig, PybulletPlatform

pytestmark = pytest.mark.sim


def first_image(cache: Path) -> tuple[Any, Path]:
    cfg = {
        "world": {"kind": "single_wall", "wall_distance_m": 1.0, "length_m": 6.0},
        "robot": {"jitter_offset_m": 0.0, "start_yaw_rad": 0.6, "jitter_yaw_rad": 0.0},
        "camera": {"width": 160, "height": 120},
        "renderer": "tiny",
        "egl_texturing": "uv",
        "cache_dir": str(cache),
    }
    platform = PybulletPlatform(PybulletConfig.model_validate(cfg))
    with platform:
        image = next(iter(platform.frames())).image
        folder = platform._scene.folder  # type: ignore[union-attr]
    return image, folder


def test_sim_truncated_texture_is_rebuilt_and_the_wall_stays_textured(tmp_path: Path) -> None:
    fresh, folder = first_image(tmp_path)
    png = folder / "wall0.png"
    data = png.read_bytes()
    png.write_bytes(data[: len(data) // 3])  # a truncated cache entry
    again, _ = first_image(tmp_path)
    assert png.read_bytes() == data  # rebuilt, byte for byte
    assert np.array_equal(again, fresh)
    # the wall is textured: the image has the shapes' ink, not only the wall's grey
    assert fresh.std() > 10


def test_slab_manifest_catches_damage_of_each_file(tmp_path: Path) -> None:
    texture = np.full((8, 16), 200, np.uint8)
    write_slab(tmp_path, "w", (1.0, 0.1, 0.5), texture)
    assert slab_ok(tmp_path, "w")
    for name in ("w.png", "w.obj", "w.mtl"):
        path = tmp_path / name
        good = path.read_bytes()
        path.write_bytes(good[:-1] + bytes([good[-1] ^ 1]))  # same size, one bit off
        assert not slab_ok(tmp_path, "w"), name
        write_slab(tmp_path, "w", (1.0, 0.1, 0.5), texture)
        assert slab_ok(tmp_path, "w") and path.read_bytes() == good
    (tmp_path / "w.json").write_text("{not json")
    assert not slab_ok(tmp_path, "w")
