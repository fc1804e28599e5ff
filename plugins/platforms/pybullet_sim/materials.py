"""Realistic wall textures: procedural materials, real photographs, user images.

``kind: realistic`` cuts each wall into segments (``segment_m`` long, seeded) and
gives each segment one material from ``materials``:

* ``brick`` — running bond, 21.5 x 6.5 cm bricks, 1 cm mortar, per-brick tone
* ``concrete`` — multi-octave noise, dark stains, formwork joints and tie holes
* ``wood`` — vertical planks, each its own tone, a noisy sinusoidal grain
* ``doors`` — plaster with doors: frame, two panels, handle, a room sign
* ``posters`` — plaster with posters whose titles and lines are cv2.putText text
* ``photos`` — plaster with framed real photographs: matplotlib's sample images
  (``grace_hopper.jpg``, ``Minduka_Present_Blue_Pack.png``; matplotlib is already a
  dependency, nothing is downloaded), randomly cropped per frame

A skirting board runs along the bottom of every wall (``skirting_m``; 0: none).
Everything is drawn in metres at ``px_per_m`` from the wall's seed, so a seed
reproduces the wall exactly. Textures are grey: the camera is.

``kind: images`` tiles the user's images along each wall (``paths``), each scaled to
``image_m`` wide (default: to the wall's height, keeping its aspect), cycling through
them from a seeded start.

Lighting variation (:func:`light`, on by default for ``realistic``): a seeded
per-wall gain, a linear gradient along the wall and pools of light under ceiling
lamps every ``lamp_m`` — multiplied into the texture.
"""

from __future__ import annotations

import hashlib
import math
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING

import cv2
import numpy as np

from tauframe.core.types import Image
from tauframe.errors import ConfigError

if TYPE_CHECKING:
    from .textures import TextureConfig

#: part of the cache key of realistic walls: bump it when a material's drawing changes
VERSION = 2

PHOTOS = ("grace_hopper.jpg", "Minduka_Present_Blue_Pack.png")

_WORDS = (
    "EXIT",
    "ROOM",
    "LAB",
    "MEETING",
    "FIRE",
    "SAFETY",
    "CAFE",
    "LIBRARY",
    "OPEN",
    "DAY",
    "ROBOT",
    "TALK",
    "SEMINAR",
    "NOTICE",
    "STAIRS",
    "LIFT",
    "WELCOME",
    "PARKING",
    "CONCERT",
    "SALE",
    "OFFICE",
    "QUIET",
    "PLEASE",
)


def realistic(cfg: TextureConfig, length_m: float, height_m: float, seed: int) -> Image:
    """A whole wall of mixed materials (rows = height, top row = top of wall)."""
    from .textures import texture_size

    w, h = texture_size(cfg, length_m, height_m)
    img = np.full((h, w), 200, np.uint8)
    rng = np.random.default_rng([seed, 2])
    ppm = w / length_m
    for x0, x1, material in layout(cfg, length_m, seed):
        c0, c1 = round(x0 * ppm), min(w, round(x1 * ppm))
        if c1 > c0:
            sub = np.ascontiguousarray(img[:, c0:c1])
            _DRAW[material](sub, ppm, rng, x0)
            img[:, c0:c1] = sub
    if cfg.skirting_m > 0:
        _skirting(img, ppm, cfg.skirting_m, rng)
    return img


def layout(cfg: TextureConfig, length_m: float, seed: int) -> list[tuple[float, float, str]]:
    """The wall's stretches: (from, to) metres along it and the material of each."""
    rng = np.random.default_rng([seed, 1])
    lo, hi = min(cfg.segment_m), max(cfg.segment_m)
    out: list[tuple[float, float, str]] = []
    x, previous = 0.0, ""
    while x < length_m:
        seg = float(rng.uniform(lo, hi))
        choices = [m for m in cfg.materials if m != previous] or list(cfg.materials)
        previous = str(choices[int(rng.integers(len(choices)))])
        out.append((x, min(length_m, x + seg), previous))
        x += seg
    return out


def light(img: Image, cfg: TextureConfig, length_m: float, seed: int) -> Image:
    """The texture under seeded lighting (see the module doc)."""
    lc = cfg.lighting
    rng = np.random.default_rng([seed, 17])
    h, w = img.shape
    x = (np.arange(w) + 0.5) / w * length_m
    g0, g1 = sorted(lc.gain)
    gain = rng.uniform(g0, g1)
    slope = rng.uniform(-1, 1) * lc.gradient
    along = gain * (1.0 + slope * (x / max(length_m, 1e-9) - 0.5))
    if lc.lamp_m > 0 and lc.lamp_gain > 0:
        phase = rng.uniform(0, lc.lamp_m)
        d = np.mod(x - phase + lc.lamp_m / 2, lc.lamp_m) - lc.lamp_m / 2
        along = along * (1.0 + lc.lamp_gain * np.exp(-((d / (0.3 * lc.lamp_m)) ** 2)))
    z = 1.0 - (np.arange(h) + 0.5) / h  # 1 at the top (lamps on the ceiling)
    up = 1.0 + lc.lamp_gain * 0.5 * (z - 0.5)
    gain_map = up[:, None].astype(np.float32) * along[None, :].astype(np.float32)
    out = img.astype(np.float32) * gain_map
    lit: Image = np.clip(np.rint(out), 0, 255).astype(np.uint8)
    return lit


# --- user images ------------------------------------------------------------------


def check_images(cfg: TextureConfig) -> None:
    """One ConfigError line for the first path that is missing or not an image."""
    if cfg.kind != "images":
        return
    if not cfg.paths:
        raise ConfigError(["platform.texture.paths: kind images needs at least one image path"])
    for i, path in enumerate(cfg.paths):
        load_image(path, i)


def image_digests(cfg: TextureConfig) -> list[str]:
    """SHA-256 of each user image (for the cache key: an image edited in place)."""
    if cfg.kind != "images":
        return []
    return [hashlib.sha256(Path(p).expanduser().read_bytes()).hexdigest() for p in cfg.paths]


def load_image(path: str, i: int) -> Image:
    p = Path(path).expanduser()
    where = f"platform.texture.paths.{i}: {path}"
    if not p.is_file():
        raise ConfigError([f"{where}: no such file"])
    data = np.fromfile(str(p), np.uint8)
    img = cv2.imdecode(data, cv2.IMREAD_GRAYSCALE) if data.size else None
    if img is None or img.size == 0:
        raise ConfigError([f"{where}: not an image OpenCV can read (PNG, JPEG, BMP, TIFF...)"])
    out: Image = img
    return out


def images(cfg: TextureConfig, length_m: float, height_m: float, seed: int) -> Image:
    """The user's images tiled along the wall, each ``image_m`` wide (or scaled to the
    wall's height), from a seeded first image."""
    from .textures import texture_size

    w, h = texture_size(cfg, length_m, height_m)
    pics = [load_image(p, i) for i, p in enumerate(cfg.paths)]
    img = np.full((h, w), cfg.background, np.uint8)
    k = int(np.random.default_rng(seed).integers(len(pics)))
    ppm = w / length_m
    c = 0
    while c < w:
        pic = pics[k % len(pics)]
        ph, pw = pic.shape
        if cfg.image_m is None:
            th, tw = h, max(1, round(pw * h / ph))
        else:
            tw = max(1, round(cfg.image_m * ppm))
            th = min(h, max(1, round(ph * tw / pw)))
        tile = cv2.resize(pic, (tw, th), interpolation=cv2.INTER_AREA)
        n = min(tw, w - c)
        img[h - th :, c : c + n] = tile[:, :n]
        c += tw
        k += 1
    return img


# --- materials ------------------------------------------------------------------------


def _noise(shape: tuple[int, int], scale_px: float, rng: np.random.Generator) -> np.ndarray:
    """Smooth noise in [-1, 1]-ish with features about ``scale_px`` across."""
    h, w = shape
    gh, gw = max(2, int(h / scale_px) + 2), max(2, int(w / scale_px) + 2)
    grid = rng.standard_normal((gh, gw)).astype(np.float32)
    out: np.ndarray = cv2.resize(grid, (w, h), interpolation=cv2.INTER_CUBIC)
    return out


def _octaves(shape: tuple[int, int], ppm: float, rng: np.random.Generator) -> np.ndarray:
    total = np.zeros(shape, np.float32)
    for scale_m, amp in ((0.8, 1.0), (0.2, 0.5), (0.05, 0.3)):
        total += amp * _noise(shape, max(2.0, scale_m * ppm), rng)
    return total


def _put(img: Image, values: np.ndarray) -> None:
    img[...] = np.clip(np.rint(values), 0, 255).astype(np.uint8)


def _brick(img: Image, ppm: float, rng: np.random.Generator, x0: float) -> None:
    h, w = img.shape
    bw, bh, joint = 0.215 * ppm, 0.065 * ppm, max(1.0, 0.01 * ppm)
    base = rng.uniform(80, 130)
    out = np.full((h, w), rng.uniform(165, 190), np.float32)  # mortar
    offset = (x0 * ppm) % bw
    row = 0
    y = float(h)
    while y > 0:
        top = y - bh - joint
        shift = -offset + (bw + joint) / 2 * (row % 2)
        x = shift - (bw + joint)
        while x < w:
            a, b = round(x + joint / 2), round(x + bw + joint / 2)
            r0, r1 = round(top + joint / 2), round(y - joint / 2)
            a, b, r0c, r1c = max(0, a), min(w, b), max(0, r0), min(h, r1)
            if b > a and r1c > r0c:
                out[r0c:r1c, a:b] = base + rng.normal(0, 18)
            x += bw + joint
        y = top
        row += 1
    out += 6.0 * _noise((h, w), 2.0, rng) + 8.0 * _noise((h, w), 0.5 * ppm, rng)
    _put(img, out)


def _concrete(img: Image, ppm: float, rng: np.random.Generator, x0: float) -> None:
    h, w = img.shape
    out = rng.uniform(135, 165) + 14.0 * _octaves((h, w), ppm, rng)
    for _ in range(int(rng.poisson(max(1.0, w / ppm * 0.8)))):  # stains, darker below
        cx, cy = rng.uniform(0, w), rng.uniform(0.3 * h, h)
        ax, ay = rng.uniform(0.1, 0.4) * ppm, rng.uniform(0.2, 0.8) * ppm
        yy, xx = np.ogrid[:h, :w]
        blob = np.exp(-(((xx - cx) / ax) ** 2) - ((yy - cy) / ay) ** 2)
        out -= rng.uniform(15, 40) * blob.astype(np.float32)
    panel_w, panel_h = 1.2 * ppm, 0.6 * ppm
    off = (x0 * ppm) % panel_w
    for x in np.arange(-off, w, panel_w):  # formwork joints and tie holes
        xi = round(x)
        if 0 <= xi < w:
            out[:, xi : xi + 1] -= 25
        for y in np.arange(h - panel_h / 2, 0, -panel_h):
            for fx in (0.25, 0.75):
                cx = round(x + fx * panel_w)
                if 0 <= cx < w:
                    cv2.circle(out, (cx, round(y)), max(1, round(0.015 * ppm)), 60.0, -1)
    for y in np.arange(h, 0, -panel_h):
        yi = round(y)
        if 0 < yi < h:
            out[yi : yi + 1, :] -= 20
    _put(img, out)


def _wood(img: Image, ppm: float, rng: np.random.Generator, x0: float) -> None:
    h, w = img.shape
    out = np.zeros((h, w), np.float32)
    yy = np.arange(h, dtype=np.float32)[:, None]
    x = 0.0
    while x < w:
        pw = rng.uniform(0.12, 0.2) * ppm
        a, b = round(x), min(w, round(x + pw))
        if b > a:
            tone = rng.uniform(90, 150)
            xs = np.arange(b - a, dtype=np.float32)[None, :]
            wobble = 6.0 * _noise((h, b - a), 0.3 * ppm, rng)
            freq = rng.uniform(0.5, 1.2) * 2 * math.pi / max(2.0, 0.012 * ppm)
            grain = np.sin(freq * (xs + wobble + 0.02 * yy))
            out[:, a:b] = tone + 14.0 * grain + 5.0 * _noise((h, b - a), 0.1 * ppm, rng)
            for _ in range(int(rng.poisson(0.8 * h / ppm))):  # knots
                centre = (round(rng.uniform(a, b)), round(rng.uniform(0, h)))
                axes = (max(1, round(0.015 * ppm)), max(1, round(0.03 * ppm)))
                cv2.ellipse(out, centre, axes, 0, 0, 360, tone - 50, -1)
            out[:, a : min(w, a + max(1, round(0.005 * ppm)))] = 40.0  # the gap
        x += pw
    _put(img, out)


def _plaster(img: Image, ppm: float, rng: np.random.Generator) -> np.ndarray:
    """Painted plaster with what such walls carry: power outlets above the skirting,
    scuffs low down, the odd fire-exit sign."""
    h, w = img.shape
    out: np.ndarray = rng.uniform(185, 215) + 4.0 * _octaves((h, w), ppm, rng)
    x = rng.uniform(0.2, 1.5) * ppm
    while x < w - 0.1 * ppm:  # outlets: a plate with two sockets, 30 cm up
        cy, half = h - 0.3 * ppm, 0.04 * ppm
        a, b = round(x - half), round(x + half)
        cv2.rectangle(out, (a, round(cy - half)), (b, round(cy + half)), 235.0, -1)
        cv2.rectangle(out, (a, round(cy - half)), (b, round(cy + half)), 120.0, 1)
        for dx in (-0.4, 0.4):
            centre = (round(x + dx * half), round(cy))
            cv2.circle(out, centre, max(1, round(0.25 * half)), 60.0, -1)
        x += rng.uniform(0.8, 2.5) * ppm
    for _ in range(int(rng.poisson(2.0 * w / ppm))):  # scuffs and marks, low down
        cx, cy = rng.uniform(0, w), h - rng.uniform(0.15, 0.9) * ppm
        axes = (max(1, round(rng.uniform(0.01, 0.05) * ppm)), max(1, round(0.01 * ppm)))
        angle = rng.uniform(-30, 30)
        cv2.ellipse(out, (round(cx), round(cy)), axes, angle, 0, 360, rng.uniform(120, 170), -1)
    if rng.random() < 0.3 and w > 0.5 * ppm:  # a fire-exit sign, 1.8 m up
        sx, sy = round(rng.uniform(0, w - 0.4 * ppm)), round(h - 1.9 * ppm)
        if sy > 0:
            cv2.rectangle(out, (sx, sy), (round(sx + 0.35 * ppm), round(sy + 0.15 * ppm)), 70.0, -1)
            _text(out, "EXIT", sx + 0.05 * ppm, sy + 0.11 * ppm, 0.08 * ppm, 235.0)
    return out


def _doors(img: Image, ppm: float, rng: np.random.Generator, x0: float) -> None:
    h, w = img.shape
    out = _plaster(img, ppm, rng)
    dw, dh, frame = 0.9 * ppm, min(2.1 * ppm, 0.9 * h), 0.06 * ppm
    room = int(rng.integers(100, 400))
    x = rng.uniform(0.3, 1.0) * ppm
    while x + dw + 2 * frame < w:
        tone = rng.uniform(60, 140)
        a, b = round(x), round(x + dw + 2 * frame)
        top = round(h - dh - frame)
        cv2.rectangle(out, (a, top), (b, h), tone - 35, -1)  # frame
        cv2.rectangle(out, (round(a + frame), round(top + frame)), (round(b - frame), h), tone, -1)
        for p0, p1 in ((0.08, 0.45), (0.52, 0.92)):  # two panels
            r0, r1 = round(top + frame + p0 * dh), round(top + frame + p1 * dh)
            cv2.rectangle(
                out, (round(a + 2.5 * frame), r0), (round(b - 2.5 * frame), r1), tone + 18, 2
            )
        hy = round(h - 1.0 * ppm)
        hx = round(b - frame - 0.1 * ppm)
        cv2.circle(out, (hx, hy), max(2, round(0.03 * ppm)), 230.0, -1)
        cv2.rectangle(out, (hx - round(0.12 * ppm), hy - 2), (hx, hy + 2), 230.0, -1)
        sx, sy = round(b + 0.15 * ppm), round(h - 1.6 * ppm)  # the room sign
        if sx + 0.3 * ppm < w and sy > 0:
            cv2.rectangle(out, (sx, sy), (round(sx + 0.3 * ppm), round(sy + 0.12 * ppm)), 40.0, -1)
            _text(out, str(room), sx + 0.03 * ppm, sy + 0.09 * ppm, 0.06 * ppm, 235.0)
        room += 1
        x = b + rng.uniform(0.5, 1.8) * ppm
    _put(img, out)


def _posters(img: Image, ppm: float, rng: np.random.Generator, x0: float) -> None:
    h, w = img.shape
    out = _plaster(img, ppm, rng)
    x = rng.uniform(0.1, 0.6) * ppm
    while True:
        pw, ph = rng.uniform(0.4, 0.7) * ppm, rng.uniform(0.5, 0.9) * ppm
        if x + pw >= w:
            break
        top = round(h - rng.uniform(1.3, 1.8) * ppm - ph / 2)
        top = max(0, top)
        a, b, bottom = round(x), round(x + pw), min(h, round(top + ph))
        paper = rng.uniform(200, 250) if rng.random() < 0.7 else rng.uniform(60, 120)
        ink = 30.0 if paper > 160 else 235.0
        cv2.rectangle(out, (a, top), (b, bottom), paper, -1)
        cv2.rectangle(out, (a, top), (b, bottom), ink, 1)
        size = 0.07 * ppm
        _text(out, str(rng.choice(_WORDS)), a + 0.04 * ppm, top + 0.12 * ppm, size, ink)
        if rng.random() < 0.5:  # a picture block
            r0, r1 = round(top + 0.18 * ppm), round(top + 0.18 * ppm + 0.3 * (bottom - top))
            cv2.rectangle(out, (round(a + 0.05 * ppm), r0), (round(b - 0.05 * ppm), r1), ink, -1)
        y = top + 0.5 * (bottom - top)
        while y < bottom - 0.04 * ppm:
            line = " ".join(str(rng.choice(_WORDS)).lower() for _ in range(3))
            _text(out, line, a + 0.04 * ppm, y, 0.03 * ppm, ink, clip=b - 0.02 * ppm)
            y += 0.05 * ppm
        x = b + rng.uniform(0.2, 1.0) * ppm
    _put(img, out)


def _photos(img: Image, ppm: float, rng: np.random.Generator, x0: float) -> None:
    h, w = img.shape
    out = _plaster(img, ppm, rng)
    pics = _photo_images()
    x = rng.uniform(0.2, 0.6) * ppm
    while True:
        fw, fh = rng.uniform(0.5, 0.9) * ppm, rng.uniform(0.4, 0.8) * ppm
        if x + fw >= w or not pics:
            break
        top = max(0, round(h - 1.5 * ppm - fh / 2))
        a, b, bottom = round(x), round(x + fw), min(h, round(top + fh))
        border = max(2, round(0.04 * ppm))
        cv2.rectangle(out, (a, top), (b, bottom), rng.uniform(20, 60), -1)
        pic = pics[int(rng.integers(len(pics)))]
        iw, ih = b - a - 2 * border, bottom - top - 2 * border
        if iw > 4 and ih > 4:
            crop = _crop(pic, iw / ih, rng)
            out[top + border : top + border + ih, a + border : a + border + iw] = cv2.resize(
                crop, (iw, ih), interpolation=cv2.INTER_AREA
            )
        x = b + rng.uniform(0.4, 1.2) * ppm
    _put(img, out)


@lru_cache(maxsize=1)
def _photo_images() -> tuple[Image, ...]:
    """matplotlib's sample photographs in grey (empty if an install lacks them)."""
    import matplotlib

    folder = Path(matplotlib.get_data_path()) / "sample_data"
    out = []
    for name in PHOTOS:
        img = cv2.imread(str(folder / name), cv2.IMREAD_GRAYSCALE)
        if img is not None:
            out.append(img)
    return tuple(out)


def _crop(pic: Image, aspect: float, rng: np.random.Generator) -> Image:
    ph, pw = pic.shape
    scale = rng.uniform(0.5, 1.0)
    ch = max(4, round(min(ph, pw / aspect) * scale))
    cw = max(4, min(pw, round(ch * aspect)))
    r, c = int(rng.integers(0, ph - ch + 1)), int(rng.integers(0, pw - cw + 1))
    out: Image = pic[r : r + ch, c : c + cw]
    return out


def _skirting(img: Image, ppm: float, height_m: float, rng: np.random.Generator) -> None:
    h, w = img.shape
    sh = min(h, max(2, round(height_m * ppm)))
    tone = rng.uniform(40, 90)
    band = tone + 4.0 * _noise((sh, w), 0.2 * ppm, rng)
    band[: max(1, sh // 8)] += 40  # the lit top edge
    img[h - sh :, :] = np.clip(np.rint(band), 0, 255).astype(np.uint8)


def _text(
    out: np.ndarray,
    text: str,
    x: float,
    y: float,
    height_px: float,
    shade: float,
    clip: float | None = None,
) -> None:
    """``text`` with its baseline at y, about ``height_px`` tall."""
    scale = max(0.2, height_px / 22.0)
    thick = max(1, round(scale * 1.5))
    if clip is not None:
        while text:
            (tw, _), _ = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, scale, thick)
            if x + tw <= clip:
                break
            text = text[:-1]
    # putText draws on 8-bit images only: draw a coverage mask, then blend it in
    (tw, th), base = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, scale, thick)
    x0, y0 = max(0, round(x) - 2), max(0, round(y) - th - 2)
    x1, y1 = min(out.shape[1], round(x) + tw + 2), min(out.shape[0], round(y) + base + 2)
    if x1 <= x0 or y1 <= y0:
        return
    mask = np.zeros((y1 - y0, x1 - x0), np.uint8)
    org = (round(x) - x0, round(y) - y0)
    cv2.putText(mask, text, org, cv2.FONT_HERSHEY_SIMPLEX, scale, 255, thick, cv2.LINE_AA)
    m = mask.astype(np.float32) / 255.0
    out[y0:y1, x0:x1] = out[y0:y1, x0:x1] * (1.0 - m) + shade * m


_DRAW = {
    "brick": _brick,
    "concrete": _concrete,
    "wood": _wood,
    "doors": _doors,
    "posters": _posters,
    "photos": _photos,
}


def floor_tiles(size_m: tuple[float, float], tile_m: float, seed: int) -> Image:
    """A floor of square tiles (``tile_m``) with grout and per-tile tone, at most
    4096 px a side."""
    from .textures import texture_width

    ppm = min(100.0, 4096 / max(size_m))
    w, h = texture_width(size_m[0] * ppm), max(4, round(size_m[1] * ppm))
    rng = np.random.default_rng([seed, 23])
    t = tile_m * ppm
    nx, ny = int(w / t) + 1, int(h / t) + 1
    tones = rng.uniform(100, 160, (ny, nx)).astype(np.float32)
    cols = (np.arange(w) / t).astype(int)
    rows = (np.arange(h) / t).astype(int)
    out = tones[rows][:, cols] + 5.0 * _noise((h, w), max(2.0, 0.1 * ppm), rng)
    grout = max(1, round(0.01 * ppm))
    for c in np.arange(0, w, t):
        out[:, round(c) : round(c) + grout] = 70
    for r in np.arange(0, h, t):
        out[round(r) : round(r) + grout, :] = 70
    img: Image = np.clip(np.rint(out), 0, 255).astype(np.uint8)
    return img
