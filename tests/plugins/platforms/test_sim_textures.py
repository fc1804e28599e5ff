"""Wall textures and their files: density, seeding, OBJ meshes, the cache."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
from tauframe.plugins.platforms.pybullet_sim.meshes import (
    cache_root,
    slab_obj,
    use_folder,
    write_slab,
)
from tauframe.plugins.platforms.pybullet_sim.textures import (
    TextureConfig,
    count_shapes,
    shape_density,
    wall_texture,
)


def test_texture_density_parameter_sets_the_shape_count() -> None:
    """Bernoulli shapes: the count follows p x cells (binomial), so p is a density dial."""
    counts = {}
    for p in (0.04, 0.16):
        cfg = TextureConfig(p=p, cell_m=0.1, px_per_m=400)
        img = wall_texture(cfg, 20.0, 2.5, seed=3)
        counts[p] = count_shapes(img, cfg.background)
        cells = (20.0 / 0.1) * (2.5 / 0.1)
        sd = np.sqrt(cells * p * (1 - p))
        # touching neighbours merge into one blob, so allow a little below p x cells
        assert cells * p - 4 * sd - 0.1 * cells * p < counts[p] < cells * p + 4 * sd
    assert counts[0.16] > 3 * counts[0.04]
    assert shape_density(TextureConfig(p=0.08, cell_m=0.1)) == pytest.approx(8.0)


def test_texture_is_reproducible_from_its_seed() -> None:
    cfg = TextureConfig()
    a, b = wall_texture(cfg, 5.0, 2.5, 1), wall_texture(cfg, 5.0, 2.5, 1)
    c = wall_texture(cfg, 5.0, 2.5, 2)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_texture_kinds_posters_and_featureless() -> None:
    posters = TextureConfig(kind="posters", posters_per_m2=1.0, poster_m=0.3)
    img = wall_texture(posters, 10.0, 2.5, 0)
    n = count_shapes(img, posters.background)
    assert 10 < n < 45  # Poisson(25) posters, some overlapping
    blank = TextureConfig(kind="featureless")
    img = wall_texture(blank, 10.0, 2.5, 0)
    assert count_shapes(img, blank.background) == 0 and int(img.std()) == 0


def test_texture_width_is_a_multiple_of_four() -> None:
    """OpenGL reads RGB rows 4-byte aligned: any other width shears the texture."""
    for length in (1.0, 1.013, 3.33, 7.77):
        assert wall_texture(TextureConfig(px_per_m=97), length, 2.5, 0).shape[1] % 4 == 0
    with pytest.raises(ValueError, match=r"not a multiple of 4"):
        write_slab(Path("/nonexistent"), "x", (1, 0.1, 1), np.zeros((4, 6), np.uint8))


def test_slab_obj_is_a_closed_box_with_uvs(tmp_path: Path) -> None:
    text = slab_obj(4.0, 0.1, 2.5, "wall.png")
    verts = [tuple(map(float, ln.split()[1:])) for ln in text.splitlines() if ln.startswith("v ")]
    faces = [ln for ln in text.splitlines() if ln.startswith("f ")]
    assert len(verts) == 8 and len(faces) == 12
    v = np.array(verts)
    assert np.allclose(v.min(axis=0), [-2.0, -0.05, 0.0]) and np.allclose(
        v.max(axis=0), [2, 0.05, 2.5]
    )
    # every edge of a closed triangle mesh is shared by exactly two triangles
    edges: dict[tuple[int, int], int] = {}
    for f in faces:
        idx = [int(c.split("/")[0]) for c in f.split()[1:]]
        for a, b in zip(idx, idx[1:] + idx[:1], strict=True):
            key = (min(a, b), max(a, b))
            edges[key] = edges.get(key, 0) + 1
    assert set(edges.values()) == {2}
    obj = write_slab(tmp_path, "w", (4.0, 0.1, 2.5), np.full((8, 16), 100, np.uint8))
    assert obj.is_file() and (tmp_path / "w.mtl").read_text().endswith("map_Kd w.png\n")
    png = cv2.imread(str(tmp_path / "w.png"))
    assert png.shape == (8, 16, 3)


def test_cache_root_prefers_config_then_environment(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    assert cache_root(str(tmp_path / "c")) == tmp_path / "c"
    monkeypatch.setenv("TAUFRAME_CACHE", str(tmp_path / "env"))
    assert cache_root(None) == tmp_path / "env"


def test_cache_keeps_the_most_recently_used_folders(tmp_path: Path) -> None:
    import os

    for i in range(5):
        use_folder(tmp_path, f"k{i}", keep=10)
        os.utime(tmp_path / f"k{i}", (i, i))  # k0 oldest
    use_folder(tmp_path, "k0", keep=3)  # used again: now the newest
    assert sorted(p.name for p in tmp_path.iterdir()) == ["k0", "k3", "k4"]


@pytest.mark.sim
def test_texture_density_changes_the_detected_feature_count(tmp_path: Path) -> None:
    """What a density sweep varies: corners the detector finds in the rendered view."""
    from tauframe.plugins.platforms.pybullet_sim.platform import PybulletConfig, PybulletPlatform

    counts = {}
    for p in (0.03, 0.12, 0.0):
        kind = "featureless" if p == 0.0 else "bernoulli"
        cfg = PybulletConfig.model_validate(
            {
                "world": {"kind": "corridor", "length_m": 10.0},
                "texture": {"kind": kind, "p": p or 0.1},
                "renderer": "tiny",
                "cache_dir": str(tmp_path),
            }
        )
        with PybulletPlatform(cfg) as plat:
            image = next(plat.frames()).image
        fast = cv2.FastFeatureDetector_create(threshold=20)
        counts[p] = len(fast.detect(image, None))
    assert counts[0.12] > 2.5 * counts[0.03] > 0, counts
    assert counts[0.0] < 0.2 * counts[0.03], counts  # only the wall/floor seams remain


@pytest.mark.sim
def test_texture_blank_walls_leave_one_side_featureless(tmp_path: Path) -> None:
    """Fault tests blank chosen walls: here the corridor's left wall (index 0)."""
    from tauframe.plugins.platforms.pybullet_sim.platform import PybulletConfig, PybulletPlatform

    cfg = PybulletConfig.model_validate(
        {
            "world": {"kind": "corridor", "length_m": 10.0},
            "texture": {"blank_walls": [0]},
            "renderer": "tiny",
            "cache_dir": str(tmp_path),
        }
    )
    with PybulletPlatform(cfg) as plat:
        image = next(plat.frames()).image
    corners = cv2.FastFeatureDetector_create(threshold=20).detect(image, None)
    xs = np.array([k.pt[0] for k in corners])
    left, right = int((xs < 100).sum()), int((xs > 220).sum())
    assert right > 10 and left < 0.2 * right, (left, right)
