"""The world as pybullet bodies: textured wall meshes, a floor, and rendering them.

Two ways of putting a texture on a wall, same picture:

* ``uv``: each wall's OBJ carries UVs spanning its texture. Works in TinyRenderer
  and in EGL.
* ``projective`` (EGL only): texture coordinates come from the world position,
  u = (x cos t + y sin t) / S and v = z / H, through pybullet's projective-texture
  mode. Why bother: pybullet's OpenGL path renders a 4096^2 shadow map for every
  image, which on llvmpipe costs ~9 ms whatever the image size; the projective
  mode is a single pass without it (~2 ms at 320x240). Each wall's texture is
  resampled so its columns land where its UV texture's would (one period of u
  spans more than the wall, so nothing repeats), hence the same walls.
"""

from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import cv2
import numpy as np

from tauframe.core.types import FloatArray, Image

from .materials import floor_tiles
from .meshes import slab_ok, write_slab
from .renderer import quiet_fds
from .textures import TextureConfig, texture_size, texture_width, wall_texture
from .tiles import MAX_TEXTURE_PX, add_tiled_wall, needs_tiles
from .worlds import Wall, World

Texturing = Literal["uv", "projective"]
LIGHT_DIRECTION = [0.4, 0.25, 1.0]


@dataclass(frozen=True)
class Projector:
    """World -> texture coordinates for the projective mode (see the module doc)."""

    theta: float
    span: float
    height: float

    def u_axis(self) -> FloatArray:
        return np.array([math.cos(self.theta), math.sin(self.theta)])

    def matrix(self) -> list[float]:
        """Column-major 4x4 whose xy / z is (u, v): the third row is (0, 0, 0, 1)."""
        c, s = self.u_axis()
        M = np.zeros((4, 4))
        M[0, :] = [c / self.span, s / self.span, 0.0, 0.0]
        M[1, :] = [0.0, 0.0, 1.0 / self.height, 0.0]
        M[2, 3] = 1.0
        M[3, 3] = 1.0
        out: list[float] = M.T.reshape(-1).tolist()
        return out


def choose_projector(world: World, min_cos: float = 0.3) -> Projector | None:
    """The u axis farthest from perpendicular to every wall; None if some wall would
    get (almost) no u gradient, where the UV mode must be used instead."""
    if not world.walls:
        return None
    yaws = np.array([w.yaw for w in world.walls])
    thetas = np.radians(np.arange(0.0, 180.0, 0.5))
    score = np.abs(np.cos(yaws[None, :] - thetas[:, None])).min(axis=1)
    best = int(np.argmax(score))
    if score[best] < min_cos:
        return None
    theta = float(thetas[best])
    spans = [w.length * abs(math.cos(w.yaw - theta)) for w in world.walls]
    height = max(w.height for w in world.walls)
    return Projector(theta, 1.05 * max(spans) + 0.5, height)


def projective_texture(
    tex: Image, wall: Wall, proj: Projector, px_per_m: float, background: int
) -> Image:
    """Resample a wall's UV texture (columns = metres from wall.a at px_per_m) into
    one period of the projective u coordinate."""
    c = math.cos(wall.yaw - proj.theta)
    metres_per_period = proj.span / abs(c)
    width = min(MAX_TEXTURE_PX, texture_width(metres_per_period * px_per_m))
    # u at the seen face, which lies half a thickness off the slab's centre line
    n = np.array([-math.sin(wall.yaw), math.cos(wall.yaw)])
    face = np.array(wall.centre) + wall.face * wall.thickness / 2 * n
    u_c = float(face @ proj.u_axis()) / proj.span
    u = (np.arange(width) + 0.5) / width
    xi = (u - u_c + np.round(u_c - u)) * proj.span / c  # metres from the wall centre
    # UV mode: u = 0 at the slab's local -x end, i.e. at wall.a
    cols = (xi + wall.length / 2) * tex.shape[1] / wall.length - 0.5
    map_x = np.broadcast_to(cols.astype(np.float32), (tex.shape[0], width))
    rows = np.arange(tex.shape[0], dtype=np.float32)
    map_y = np.broadcast_to(rows[:, None], (tex.shape[0], width))
    out: Image = cv2.remap(
        tex,
        np.ascontiguousarray(map_x),
        np.ascontiguousarray(map_y),
        cv2.INTER_LINEAR,
        borderMode=cv2.BORDER_CONSTANT,
        borderValue=background,
    )
    return out


class Scene:
    """Walls and floor in one pybullet client, and the camera render call."""

    def __init__(
        self,
        client: Any,
        world: World,
        texture: TextureConfig,
        seed: int,
        folder: Path,
        texturing: Texturing,
    ) -> None:
        self.p = client
        self.world = world
        # a tiled floor has texture coordinates of its own: the UV mode draws it
        projective = (
            texturing == "projective"
            and not needs_tiles(world, texture)
            and texture.floor == "plain"
        )
        self.projector = choose_projector(world) if projective else None
        self.texturing: Texturing = "projective" if self.projector is not None else "uv"
        self.folder = folder
        self.wall_bodies: list[int] = []
        for i, wall in enumerate(world.walls):
            self.wall_bodies.append(self._add_wall(i, wall, texture, seed))
        self.floor = self._add_floor(texture, seed)
        self._renders = 0

    def _add_wall(self, i: int, wall: Wall, cfg: TextureConfig, seed: int) -> int:
        p = self.p
        if wall.part != "wall" and cfg.kind == "realistic":  # clutter: one material each
            material = "wood" if wall.part == "box" else "concrete"
            update = {"materials": [material], "skirting_m": 0.0, "segment_m": (1e3, 1e3)}
            cfg = cfg.model_copy(update=update)
        if max(texture_size(cfg, wall.length, wall.height)) > MAX_TEXTURE_PX:  # 400 m walls
            wcfg = cfg.model_copy(update={"kind": "featureless"}) if i in cfg.blank_walls else cfg
            return add_tiled_wall(p, self.folder, i, wall, wcfg, wall_seed(seed, i))
        size = (wall.length, wall.thickness, wall.height)
        uv_stem = f"wall{i}"
        stem = uv_stem if self.projector is None else f"wall{i}_projective"
        obj = self.folder / f"{stem}.obj"
        if not slab_ok(self.folder, stem):
            blank = cfg.model_copy(update={"kind": "featureless"})
            wcfg = blank if i in cfg.blank_walls else cfg
            tex = wall_texture(wcfg, wall.length, wall.height, wall_seed(seed, i))
            write_slab(self.folder, uv_stem, size, tex)
            if self.projector is not None:
                ptex = projective_texture(tex, wall, self.projector, cfg.px_per_m, cfg.background)
                write_slab(self.folder, stem, size, ptex)
        vis = p.createVisualShape(p.GEOM_MESH, fileName=str(obj), specularColor=[0, 0, 0])
        half = [wall.length / 2, wall.thickness / 2, wall.height / 2]
        col = p.createCollisionShape(
            p.GEOM_BOX, halfExtents=half, collisionFramePosition=[0, 0, wall.height / 2]
        )
        cx, cy = wall.centre
        orn = p.getQuaternionFromEuler([0, 0, wall.yaw])
        return int(p.createMultiBody(0, col, vis, [cx, cy, 0.0], orn))

    def _add_floor(self, cfg: TextureConfig, seed: int) -> int:
        p = self.p
        pts = [pt for w in self.world.walls for pt in (w.a, w.b)] or [(0.0, 0.0)]
        pts += [self.world.start[:2], *self.world.goal]
        xy = np.array(pts)
        lo, hi = xy.min(axis=0) - 10.0, xy.max(axis=0) + 10.0
        size = (float(hi[0] - lo[0]), float(hi[1] - lo[1]), 0.02)
        if cfg.floor == "tiles":
            tex = floor_tiles((size[0], size[1]), cfg.tile_m, seed)
        else:
            tex = np.full((4, 4), cfg.floor_grey, np.uint8)
        obj = write_slab(self.folder, "floor", size, tex)
        vis = p.createVisualShape(p.GEOM_MESH, fileName=str(obj), specularColor=[0, 0, 0])
        # one body: the slab's top face and the collision plane both at z = 0. (A
        # collision-only plane body crashes the EGL plugin and TinyRenderer draws it
        # as a checkerboard.)
        col = p.createCollisionShape(p.GEOM_PLANE, collisionFramePosition=[0, 0, 0.02])
        centre = (lo + hi) / 2
        return int(p.createMultiBody(0, col, vis, [float(centre[0]), float(centre[1]), -0.02]))

    def render(
        self,
        width: int,
        height: int,
        view: list[float],
        projection: list[float],
        renderer_flag: int,
        segmentation: bool,
    ) -> tuple[Image, FloatArray, Any]:
        """(grey image, raw [0, 1] depth buffer, segmentation mask or None)."""
        p = self.p
        flags = 0 if segmentation else p.ER_NO_SEGMENTATION_MASK
        kwargs: dict[str, Any] = {}
        if self.projector is not None:
            flags |= p.ER_USE_PROJECTIVE_TEXTURE
            m = self.projector.matrix()
            kwargs = {"projectiveTextureView": _IDENTITY, "projectiveTextureProj": m}
        # the EGL plugin prints its GL vendor on one of the first images of a mode
        with quiet_fds() if self._renders < 3 else contextlib.nullcontext():
            _, _, rgba, depth, seg = p.getCameraImage(
                width,
                height,
                view,
                projection,
                renderer=renderer_flag,
                flags=flags,
                shadow=0,
                lightDirection=LIGHT_DIRECTION,
                **kwargs,
            )
        self._renders += 1
        rgba = np.asarray(rgba, np.uint8).reshape(height, width, 4)
        grey: Image = cv2.cvtColor(rgba, cv2.COLOR_RGBA2GRAY)
        buf = np.asarray(depth, np.float64).reshape(height, width)
        mask = np.asarray(seg, np.int64).reshape(height, width) if segmentation else None
        return grey, buf, mask


_IDENTITY = np.eye(4).reshape(-1).tolist()


def wall_seed(seed: int, i: int) -> int:
    """Each wall its own texture, all of them reproducible from the platform seed."""
    return seed * 1009 + i
