"""Realistic worlds (issue 12, item 6): procedural materials and photographs, user
images as textures, lighting variation, clutter that counts as walls."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest
from tauframe.plugins.platforms.pybullet_sim import materials
from tauframe.plugins.platforms.pybullet_sim.platform import PybulletConfig, PybulletPlatform
from tauframe.plugins.platforms.pybullet_sim.textures import (
    ALL_MATERIALS,
    TextureConfig,
    wall_texture,
)
from tauframe.plugins.platforms.pybullet_sim.worlds import WorldConfig, build_world

from tauframe.cli import main
from tauframe.errors import ConfigError

CLUTTER = {"boxes": 8, "pillars": 4}


def _orb(img: Any) -> int:
    return len(cv2.ORB_create(nfeatures=2000).detect(img, None))


def first_frame(tmp_path: Path, texture: dict[str, Any], seed: int = 0, **world: Any) -> Any:
    cfg = {
        "seed": seed,
        "world": {"kind": "corridor", "length_m": 12.0, **world},
        "texture": texture,
        "renderer": "tiny",
        "egl_texturing": "uv",
        "cache_dir": str(tmp_path / "cache"),
    }
    platform = PybulletPlatform(PybulletConfig.model_validate(cfg))
    with platform:
        image = next(iter(platform.frames())).image
        folder = platform._scene.folder  # type: ignore[union-attr]
    return image, folder


# --- textures, no rendering -------------------------------------------------------


@pytest.mark.parametrize("material", ALL_MATERIALS)
def test_each_material_is_textured_and_seeded(material: str) -> None:
    cfg = TextureConfig(kind="realistic", materials=[material])  # type: ignore[list-item]
    a = wall_texture(cfg, 6.0, 2.5, 1)
    assert a.shape == (250, 600) and a.dtype == np.uint8
    assert np.array_equal(a, wall_texture(cfg, 6.0, 2.5, 1))
    assert not np.array_equal(a, wall_texture(cfg, 6.0, 2.5, 2))
    assert a.std() > 15  # not a blank wall
    assert _orb(a) > 50, material  # corners for the tracker on the texture itself


def test_realistic_mixes_materials_along_a_wall() -> None:
    """Segments of one wall differ: the per-metre column statistics are not one
    material's (a long wall draws several of the six)."""
    cfg = TextureConfig(kind="realistic", lighting={"enabled": False})
    img = wall_texture(cfg, 30.0, 2.5, 4)
    cols = img[:200].reshape(200, 30, 100).std(axis=(0, 2))  # per metre, above skirting
    assert cols.max() - cols.min() > 10
    # the skirting board: the bottom 12 cm darker than the wall above
    assert img[-10:].mean() < img[-60:-20].mean() - 30


def test_photographs_come_from_the_installed_matplotlib() -> None:
    assert len(materials._photo_images()) == len(materials.PHOTOS)


def test_lighting_varies_per_wall_and_can_be_switched_off() -> None:
    flat = np.full((250, 600), 100, np.uint8)
    cfg = TextureConfig(kind="realistic")
    assert cfg.lit() and not TextureConfig().lit()
    a, b = materials.light(flat, cfg, 6.0, 1), materials.light(flat, cfg, 6.0, 2)
    assert a.std() > 2 and not np.array_equal(a, b)
    off = TextureConfig(kind="realistic", lighting={"enabled": False}, materials=["brick"])
    on = off.model_copy(update={"lighting": off.lighting.model_copy(update={"enabled": True})})
    assert not np.array_equal(wall_texture(off, 6.0, 2.5, 3), wall_texture(on, 6.0, 2.5, 3))


def test_floor_tiles_have_grout_and_tones() -> None:
    img = materials.floor_tiles((20.0, 10.0), 0.5, 0)
    assert max(img.shape) <= 4096 and img.shape[1] % 4 == 0
    assert (img == 70).mean() > 0.01 and img.std() > 10


# --- user images ----------------------------------------------------------------------


def test_images_kind_tiles_the_user_images(tmp_path: Path) -> None:
    pic = np.zeros((100, 50), np.uint8)
    pic[:, 25:] = 255
    path = tmp_path / "pic.png"
    cv2.imwrite(str(path), pic)
    cfg = TextureConfig(kind="images", paths=[str(path)], image_m=0.5, lighting={"enabled": False})
    img = wall_texture(cfg, 4.0, 2.5, 0)
    assert img.shape == (250, 400)
    row = img[200]  # each copy 0.5 m wide: black then white halves, 8 copies
    assert row[10] < 20 and row[40] > 235 and row[60] < 20 and row[90] > 235
    fitted = TextureConfig(kind="images", paths=[str(path)], lighting={"enabled": False})
    img = wall_texture(fitted, 4.0, 2.5, 0)  # scaled to the wall's height: 1.25 m wide
    assert img[100, 60] < 20 and img[100, 70] > 235


def test_images_kind_errors_name_the_path_and_field(tmp_path: Path) -> None:
    missing = tmp_path / "nope.png"
    junk = tmp_path / "junk.png"
    junk.write_text("not an image")
    for paths, want in (([], "needs at least one"), ([str(missing)], "no such file")):
        with pytest.raises(ConfigError) as err:
            materials.check_images(TextureConfig(kind="images", paths=paths))
        assert want in str(err.value)
    with pytest.raises(ConfigError) as err:
        materials.check_images(TextureConfig(kind="images", paths=[str(junk)]))
    assert str(err.value).startswith(f"platform.texture.paths.0: {junk}: not an image")
    corridor = "configs/corridor.yaml"
    args = ["validate", corridor, "--quiet", "--set", "platform.texture.kind=images"]
    assert main([*args, "--set", f"platform.texture.paths=[{missing}]"]) == 2
    assert main([*args, "--set", f"platform.texture.paths=[{junk}]"]) == 2


# --- clutter geometry -------------------------------------------------------------------


@pytest.mark.parametrize("kind", ["corridor", "L", "S", "T", "single_wall"])
def test_clutter_narrows_but_never_closes_the_way(kind: str) -> None:
    cfg = WorldConfig(kind=kind, width_m=3.0, clutter=CLUTTER)  # type: ignore[arg-type]
    plain = build_world(cfg.model_copy(update={"clutter": WorldConfig().clutter}))
    for seed in range(4):
        world = build_world(cfg, seed)
        items = world.walls[len(plain.walls) :]
        assert world.walls[: len(plain.walls)] == plain.walls  # the walls keep their indices
        assert items and all(w.part in ("box", "pillar") for w in items)
        assert world == build_world(cfg, seed)  # seeded
        others = world.slabs
        for j, item in enumerate(items):
            # against its wall's seen face: touching one wall...
            dist = others.point_distance(np.array(item.centre))
            touching = [i for i in range(len(plain.walls)) if dist[i] <= item.thickness / 2 + 1e-6]
            assert touching, (seed, item)
            # ...and at least min_gap_m from every other wall and item (the distance
            # from its centre line bounds the distance from its footprint from above)
            gaps = others.segment_distance(np.array(item.a), np.array(item.b))
            me = len(plain.walls) + j
            far = [g for i, g in enumerate(gaps) if i not in touching and i != me]
            assert min(far) >= cfg.clutter.min_gap_m - 1e-6
        # the start is clear
        assert world.wall_distance(*world.start[:2]) >= min(
            cfg.clutter.clear_start_m, plain.wall_distance(*plain.start[:2])
        )
    assert build_world(cfg, 0) != build_world(cfg, 1)


def test_clutter_counts_as_walls_for_collisions() -> None:
    """The swept collision sees a box: a path through it contacts, although it keeps
    clear of the corridor's own walls."""
    cfg = WorldConfig(kind="corridor", width_m=3.0, length_m=20.0, clutter={"boxes": 6})
    world = build_world(cfg, 0)
    box = next(w for w in world.walls if w.part == "box")
    plain = build_world(cfg.model_copy(update={"clutter": WorldConfig().clutter}))
    cx, cy = box.centre
    path = [(cx - 2.0, cy), (cx + 2.0, cy)]
    assert world.sweep(path, 0.3).contact is not None
    assert world.wall_distance(cx, cy) == 0.0
    assert plain.sweep([(cx - 2.0, 0.0), (cx + 2.0, 0.0)], 0.3).contact is None


def test_clutter_refuses_a_gap_the_robot_cannot_pass_and_world_files() -> None:
    corridor = "configs/corridor.yaml"
    small = "platform.world.clutter={boxes: 3, min_gap_m: 0.5}"
    assert main(["validate", corridor, "--quiet", "--set", small]) == 2
    with pytest.raises(ConfigError, match=r"platform\.world\.clutter"):
        build_world(WorldConfig(file="x.yaml", clutter={"boxes": 1}))


# --- rendered ------------------------------------------------------------------------


@pytest.mark.sim
@pytest.mark.parametrize(
    "texture",
    [
        {"kind": "realistic"},
        {"kind": "realistic", "floor": "tiles"},
        *({"kind": "realistic", "materials": [m]} for m in ALL_MATERIALS),
    ],
    ids=lambda t: "+".join(t.get("materials", [])) or t.get("floor", "mix"),
)
def test_sim_realistic_frames_have_features(tmp_path: Path, texture: dict[str, Any]) -> None:
    """ORB finds features on the first frame (measured 90-510 on seeds 0-2 at
    320x240; a featureless world gives ~0), and a seed reproduces it through the
    verified cache."""
    image, folder = first_frame(tmp_path, texture, seed=1)
    assert 40 <= _orb(image) <= 1500
    if "materials" in texture:
        return
    png = folder / "wall0.png"
    data = png.read_bytes()
    png.write_bytes(data[: len(data) // 3])  # a damaged cache entry: rebuilt, not used
    again, folder2 = first_frame(tmp_path, texture, seed=1)
    assert folder2 == folder and np.array_equal(again, image)
    assert png.read_bytes() == data
    other, _ = first_frame(tmp_path, texture, seed=2)
    assert not np.array_equal(other, image)


@pytest.mark.sim
def test_sim_clutter_and_user_images_render(tmp_path: Path) -> None:
    image, _ = first_frame(tmp_path, {"kind": "realistic"}, seed=3, clutter=CLUTTER)
    assert _orb(image) >= 40
    path = tmp_path / "photo.png"
    cv2.imwrite(str(path), materials._photo_images()[0])
    image, folder = first_frame(tmp_path, {"kind": "images", "paths": [str(path)]})
    assert _orb(image) >= 40
    cv2.imwrite(str(path), 255 - materials._photo_images()[0])  # edited in place
    _, folder2 = first_frame(tmp_path, {"kind": "images", "paths": [str(path)]})
    assert folder2 != folder  # a new cache entry, not the stale texture
