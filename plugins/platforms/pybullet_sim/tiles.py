"""Walls whose texture is larger than one GL texture: drawn as tiles.

A wall's texture is ``length x height`` metres at ``px_per_m``: a 400 m corridor
at the default 100 px/m is 40 600 px wide, past what a GL texture holds (16 384 on
llvmpipe and most GPUs) and past OpenCV's ``remap`` (32 767), which was a
traceback. Such a wall is drawn as a grid of slabs, each at most
:data:`MAX_TEXTURE_PX` a side, each showing its piece of the one texture the wall
would have had (the same seed, the same shapes), so a tiled wall looks exactly
like the untiled one would. The wall's collision box stays one box on one body
(what contact and the episode check); the tiles are visual shapes, the first on
that body, the others on bodies of their own (a segmentation mask shows those
bodies' ids). Tiled scenes use UV texturing (the projective mode resamples one
texture per wall).

What no tiling makes reasonable is refused before anything is built: a wall
texture of more than :data:`MAX_WALL_PX` pixels (memory; a 1e12 m wall) is one
ConfigError line naming the field, with the limit.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from tauframe.errors import ConfigError

from .meshes import slab_ok, write_slab
from .textures import TextureConfig, texture_size, wall_texture
from .worlds import Wall, World, WorldConfig

MAX_TEXTURE_PX = 16384  # GL_MAX_TEXTURE_SIZE of llvmpipe (and of most GPUs)
MAX_WALL_PX = 2**27  # 128 MiB of grey texture for one wall, generated in memory

Tile = tuple[int, int, int, int]  # columns c0:c1, rows r0:r1 of the wall's texture


def tiles(width: int, height: int, limit: int | None = None) -> list[Tile]:
    """The tile grid of a ``width x height`` texture: one tile when it fits, else equal
    pieces of at most ``limit`` (default MAX_TEXTURE_PX) a side, column edges on
    multiples of 4 (each piece must be a texture pybullet uploads intact, see
    texture_width)."""
    limit = MAX_TEXTURE_PX if limit is None else limit
    nx, ny = math.ceil(width / limit), math.ceil(height / limit)
    cols = [min(width, 4 * round(width * k / nx / 4)) for k in range(nx + 1)]
    rows = [round(height * k / ny) for k in range(ny + 1)]
    cols[-1], rows[-1] = width, height
    return [(cols[i], cols[i + 1], rows[j], rows[j + 1]) for j in range(ny) for i in range(nx)]


def needs_tiles(world: World, cfg: TextureConfig) -> bool:
    """Whether some wall's texture is larger than one GL texture."""
    return any(max(texture_size(cfg, w.length, w.height)) > MAX_TEXTURE_PX for w in world.walls)


def check_textures(world: World, cfg: TextureConfig, world_cfg: WorldConfig) -> None:
    """One ConfigError line for the first wall whose texture passes MAX_WALL_PX (or is
    not a finite size), naming the world file's wall or the generated world's fields."""
    for i, wall in enumerate(world.walls):
        area = wall.length * wall.height * cfg.px_per_m**2
        if math.isfinite(area) and area <= MAX_WALL_PX:
            continue
        where = (
            f"{world_cfg.file}: walls.{i}"
            if world_cfg.file
            else "platform.world (length_m, wall_height_m, platform.texture.px_per_m)"
        )
        raise ConfigError(
            [
                f"{where}: wall {i} is {wall.length:.4g} m x {wall.height:.4g} m, a texture of"
                f" {area:.3g} px at {cfg.px_per_m:g} px/m; at most {MAX_WALL_PX} px a wall"
                " (shorter or lower walls, or a smaller platform.texture.px_per_m)"
            ]
        )


def add_tiled_wall(p: Any, folder: Path, i: int, wall: Wall, cfg: TextureConfig, seed: int) -> int:
    """Wall ``i`` as tiles (see the module doc) with texture ``cfg`` from ``seed``;
    returns the body holding its collision box."""
    width, height = texture_size(cfg, wall.length, wall.height)
    grid = tiles(width, height)
    stems = [f"wall{i}_tile{k}" for k in range(len(grid))]
    if not all(slab_ok(folder, s) for s in stems):
        tex = wall_texture(cfg, wall.length, wall.height, seed)
        for stem, (c0, c1, r0, r1) in zip(stems, grid, strict=True):
            size = (
                (c1 - c0) / width * wall.length,
                wall.thickness,
                (r1 - r0) / height * wall.height,
            )
            write_slab(folder, stem, size, tex[r0:r1, c0:c1].copy())
    shapes = []
    for stem, (c0, c1, _, r1) in zip(stems, grid, strict=True):
        # tile centre along the wall from its centre; z of the tile's bottom edge
        dx = ((c0 + c1) / 2 / width - 0.5) * wall.length
        z0 = (1.0 - r1 / height) * wall.height
        shapes.append(
            p.createVisualShape(
                p.GEOM_MESH,
                fileName=str(folder / f"{stem}.obj"),
                specularColor=[0, 0, 0],
                visualFramePosition=[dx, 0.0, z0],
            )
        )
    half = [wall.length / 2, wall.thickness / 2, wall.height / 2]
    col = p.createCollisionShape(
        p.GEOM_BOX, halfExtents=half, collisionFramePosition=[0, 0, wall.height / 2]
    )
    cx, cy = wall.centre
    orn = p.getQuaternionFromEuler([0, 0, wall.yaw])
    body = int(p.createMultiBody(0, col, shapes[0], [cx, cy, 0.0], orn))
    for shape in shapes[1:]:
        p.createMultiBody(0, -1, shape, [cx, cy, 0.0], orn)
    return body
