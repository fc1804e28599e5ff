"""Wavefront OBJ files for textured slabs, and the on-disk cache they live in.

Why meshes and not pybullet boxes: pybullet's box primitive maps a texture once
per face at whatever aspect the face has (and the EGL renderer maps it worse), and
neither renderer can draw a mesh given inline. An OBJ slab whose long faces carry
UVs spanning the whole texture renders the same in TinyRenderer and in EGL.

Files are keyed by a hash of everything that shapes them, so a second run with the
same world and seed reuses them and two different worlds never collide. Each entry
carries a manifest of its files' sizes and hashes, checked before every use: a
damaged entry (a truncated PNG, a disk that filled up) is rebuilt, not rendered.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any

import cv2

from tauframe.core.types import Image

#: the 8 corners of a slab centred at the origin: x along the wall, y across, z up
_CORNERS = [(sx, sy, sz) for sz in (0, 1) for sy in (-1, 1) for sx in (-1, 1)]


def cache_root(configured: str | None) -> Path:
    """The cache folder: the config's, $TAUFRAME_CACHE, ~/.cache/tauframe, or a temp dir."""
    if configured:
        return Path(configured).expanduser()
    env = os.environ.get("TAUFRAME_CACHE")
    if env:
        return Path(env).expanduser()
    home = Path.home() / ".cache" / "tauframe"
    try:
        home.mkdir(parents=True, exist_ok=True)
        probe = home / ".probe"
        probe.touch()
        probe.unlink()
        return home
    except OSError:
        return Path(tempfile.gettempdir()) / "tauframe-cache"


def use_folder(root: Path, key: str, keep: int = 256) -> Path:
    """The cache folder for ``key``, marked as used now; beyond ``keep`` folders the
    least recently used go (each seed of each world has its own, ~0.5 MB)."""
    root.mkdir(parents=True, exist_ok=True)
    folder = root / key
    folder.mkdir(exist_ok=True)
    os.utime(folder)
    folders = sorted((f for f in root.iterdir() if f.is_dir()), key=lambda f: f.stat().st_mtime)
    for old in folders[: max(0, len(folders) - keep)]:
        shutil.rmtree(old, ignore_errors=True)
    return folder


def cache_key(params: dict[str, Any]) -> str:
    text = json.dumps(params, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def write_png(path: Path, image: Image) -> None:
    """Atomically (a parallel run may read the same cache), as RGB: what pybullet loads."""
    if image.shape[1] % 4:
        raise ValueError(f"{path.name}: texture width {image.shape[1]} is not a multiple of 4")
    tmp = path.with_suffix(f".{os.getpid()}.tmp.png")
    rgb = cv2.cvtColor(image, cv2.COLOR_GRAY2BGR) if image.ndim == 2 else image
    if not cv2.imwrite(str(tmp), rgb):
        raise OSError(f"cannot write {tmp}")
    tmp.replace(path)


def slab_obj(length: float, thickness: float, height: float, texture_name: str) -> str:
    """OBJ text of a slab centred at the origin (z from 0 to height).

    Both long faces map the whole texture with u growing along local +x and v up,
    i.e. u is a function of the position along the wall as in the projective mode
    (one face therefore shows the texture mirrored, which random shapes do not
    mind); the end and top faces map a sliver of it.
    """
    hx, hy = length / 2, thickness / 2
    lines = ["# tauframe slab", f"mtllib {Path(texture_name).with_suffix('.mtl').name}"]
    for sx, sy, sz in _CORNERS:
        lines.append(f"v {sx * hx:.6f} {sy * hy:.6f} {sz * height:.6f}")
    du = min(1.0, thickness / max(length, 1e-9))
    dv = min(1.0, thickness / max(height, 1e-9))
    uvs = [(0, 0), (1, 0), (1, 1), (0, 1), (0, 0), (du, 0), (du, 1), (0, 1), (1, dv), (0, dv)]
    lines += [f"vt {u:.6f} {v:.6f}" for u, v in uvs]
    normals = [(0, -1, 0), (0, 1, 0), (-1, 0, 0), (1, 0, 0), (0, 0, 1), (0, 0, -1)]
    lines += [f"vn {x} {y} {z}" for x, y, z in normals]
    lines.append("usemtl wall")
    # corner index (1-based) = 1 + ix + 2*iy + 4*iz
    quads = [
        # (corners counter-clockwise seen from outside, uv indices, normal index)
        ((1, 2, 6, 5), (1, 2, 3, 4), 1),  # y = -t/2
        ((4, 3, 7, 8), (2, 1, 4, 3), 2),  # y = +t/2 (same u direction as -t/2)
        ((3, 1, 5, 7), (5, 6, 7, 8), 3),  # x = -L/2
        ((2, 4, 8, 6), (5, 6, 7, 8), 4),  # x = +L/2
        ((5, 6, 8, 7), (1, 2, 9, 10), 5),  # top
        ((3, 4, 2, 1), (1, 2, 9, 10), 6),  # bottom
    ]
    for corners, uv, n in quads:
        a, b, c, d = (f"{v}/{t}/{n}" for v, t in zip(corners, uv, strict=True))
        lines.append(f"f {a} {b} {c}")
        lines.append(f"f {a} {c} {d}")
    return "\n".join(lines) + "\n"


def write_slab(folder: Path, stem: str, size: tuple[float, float, float], texture: Image) -> Path:
    """Write ``stem``.obj/.mtl/.png into ``folder`` unless a verified copy is there
    (:func:`slab_ok`); returns the OBJ. The manifest is written last: it marks the
    entry complete."""
    folder.mkdir(parents=True, exist_ok=True)
    obj = folder / f"{stem}.obj"
    png = folder / f"{stem}.png"
    if slab_ok(folder, stem):
        return obj
    write_png(png, texture)
    mtl = f"newmtl wall\nKa 1 1 1\nKd 1 1 1\nKs 0 0 0\nmap_Kd {png.name}\n"
    _write_text(folder / f"{stem}.mtl", mtl)
    _write_text(obj, slab_obj(*size, texture_name=png.name))
    files = {f.name: _digest(f) for f in (png, folder / f"{stem}.mtl", obj)}
    _write_text(folder / f"{stem}.json", json.dumps(files, sort_keys=True))
    return obj


def slab_ok(folder: Path, stem: str) -> bool:
    """Whether the cache entry ``stem`` is whole: its manifest lists each file's size
    and SHA-256, and every file still has them. A truncated or damaged PNG loads in
    pybullet as a blank wall with only a warning of its own (a featureless wall
    changes the experiment silently), so anything else is rebuilt."""
    try:
        files = json.loads((folder / f"{stem}.json").read_text())
        return (
            isinstance(files, dict)
            and len(files) == 3
            and all(_digest(folder / name) == list(want) for name, want in files.items())
        )
    except (OSError, ValueError, TypeError):
        return False


def _digest(path: Path) -> list[Any]:
    data = path.read_bytes()
    return [len(data), hashlib.sha256(data).hexdigest()]


def _write_text(path: Path, text: str) -> None:
    tmp = path.with_suffix(f".{os.getpid()}.tmp")
    tmp.write_text(text)
    tmp.replace(path)
