"""Detectors: the mask and max_points contract, shared parameter names, and the
tracker's per-band budgets and distance to live tracks (both reach a detector only
through its mask)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from pydantic import ValidationError
from tauframe.plugins.detectors import grid
from tauframe.plugins.detectors.fast import FastConfig, FastDetector
from tauframe.plugins.detectors.grid import GridConfig, GridPoints
from tauframe.plugins.detectors.orb import OrbConfig, OrbDetector
from tauframe.plugins.detectors.shi_tomasi import ShiTomasiConfig, ShiTomasiDetector
from tauframe.plugins.flow.pyrlk import PyrLK, PyrLKConfig

from tauframe.config.model import validate
from tauframe.config.overrides import apply_overrides
from tauframe.config.settings import Budget, Redetect
from tauframe.core.synthetic import make_texture
from tauframe.core.tracker import Tracker
from tauframe.core.types import BoolArray, CameraModel, FloatArray, Frame, Image, IntArray
from tauframe.errors import ConfigError
from tauframe.extend.manager import build_plugin_manager
from tauframe.extend.registry import build_registry

DETECTORS = {
    "orb": lambda: OrbDetector(OrbConfig()),
    "fast": lambda: FastDetector(FastConfig()),
    "shi_tomasi": lambda: ShiTomasiDetector(ShiTomasiConfig()),
    "grid": lambda: GridPoints(GridConfig()),
}
W, H = 640, 480
CAMERA = CameraModel(400.0, 400.0, W / 2, H / 2, W, H)
#: the reference code's split: 250 features in each outer band, 100 in the centre
BANDS = [
    Budget(x0=0.0, x1=5 / 12, n=250),
    Budget(x0=5 / 12, x1=7 / 12, n=100),
    Budget(x0=7 / 12, x1=1.0, n=250),
]


@pytest.fixture(scope="module")
def image() -> Image:
    return make_texture(W, H, seed=5)


def frame(image: Image, i: int = 0) -> Frame:
    return Frame(i, i / 30, image, CAMERA)


def band_of(points: FloatArray) -> IntArray:
    """0, 1, 2 for the left, centre and right band, by nearest pixel (as the mask)."""
    x = np.rint(points[:, 0])
    bands: IntArray = np.digitize(x, [round(W * 5 / 12), round(W * 7 / 12)]).astype(np.int64)
    return bands


@pytest.mark.parametrize("name", sorted(DETECTORS))
def test_detector_respects_mask_and_max_points(name: str, image: Image) -> None:
    det = DETECTORS[name]()
    mask = np.zeros((H, W), np.uint8)
    mask[100:300, 200:500] = 255
    pts = det.detect(image, mask, 150)
    assert 0 < len(pts) <= 150
    ix, iy = np.rint(pts[:, 0]).astype(int), np.rint(pts[:, 1]).astype(int)
    assert (mask[iy, ix] == 255).all()
    assert len(det.detect(image, None, 7)) <= 7


def test_fast_keeps_the_strongest_corners(image: Image) -> None:
    import cv2

    det = FastDetector(FastConfig(fast_threshold=15))
    raw = cv2.FastFeatureDetector_create(15).detect(image, None)
    best = sorted(raw, key=lambda k: -k.response)[:20]
    want = {(round(k.pt[0]), round(k.pt[1])) for k in best}
    got = {(round(x), round(y)) for x, y in det.detect(image, None, 20)}
    assert got == want


def test_grid_subsample_covers_the_allowed_area(image: Image) -> None:
    pts = GridPoints(GridConfig(spacing_px=10, margin_px=5)).detect(image, None, 100)
    assert len(pts) == 100
    # an even subsample of ~3000 grid points, not the first rows
    assert pts[:, 1].min() < 20 and pts[:, 1].max() > H - 30
    full = GridPoints(GridConfig(spacing_px=10, margin_px=5)).detect(image, None, 10**6)
    assert len(full) == len(np.arange(5, W - 5, 10)) * len(np.arange(5, H - 5, 10))


def test_detector_shared_names_survive_a_type_switch() -> None:
    """`fast_threshold` means the same in orb and fast, so the ablation is one --set."""
    reg = build_registry(build_plugin_manager(plugins=[("tauframe-grid-points", grid)]))
    data = {"platform": {"type": "synthetic"}, "detector": {"type": "orb", "fast_threshold": 12}}
    cfg = validate(apply_overrides(data, ["detector.type=fast"], "t"), reg, "t")
    detector: Any = cfg.detector  # type: ignore[attr-defined]
    assert detector.type == "fast" and detector.fast_threshold == 12
    with pytest.raises(ConfigError, match="scale_factor"):
        bad = {**data, "detector": {"type": "orb", "scale_factor": 1.3}}
        validate(apply_overrides(bad, ["detector.type=fast"], "t"), reg, "t")
    assert "grid" in reg.names("detector")


class DropBand:
    """A flow stage that keeps every point still and loses those left of ``x_max``."""

    name = "drop_band"
    Config = PyrLKConfig

    def __init__(self, x_max: float) -> None:
        self.x_max = x_max

    def track(self, prev: Image, image: Image, pts: FloatArray) -> tuple[FloatArray, BoolArray]:
        return pts.copy(), pts[:, 0] >= self.x_max


def test_budgets_fill_each_band_and_top_up_only_the_depleted_one(image: Image) -> None:
    policy = Redetect(max_features=600, min_ratio=0.9, min_tracks=0, budgets=BANDS)
    tracker = Tracker(FastDetector(FastConfig()), DropBand(-1.0), policy)
    tracker.step(frame(image))
    counts = np.bincount(band_of(tracker.tracks.points), minlength=3)
    assert counts.tolist() == [250, 100, 250]
    first_ids = set(tracker.tracks.ids.tolist())
    tracker.flow = DropBand(W * 5 / 12 - 0.5)  # the left band loses every track
    _, redetected = tracker.step(frame(image, 1))
    assert redetected
    tracks = tracker.tracks
    new = np.array([i not in first_ids for i in tracks.ids.tolist()])
    assert (band_of(tracks.points[new]) == 0).all() and new.sum() == 250
    assert np.bincount(band_of(tracks.points), minlength=3).tolist() == [250, 100, 250]


def test_budgets_without_a_cap_are_rejected() -> None:
    with pytest.raises(ValidationError, match="budgets ask for 600 features but max_features"):
        Redetect(max_features=500, budgets=BANDS)
    with pytest.raises(ValidationError, match="x0 < x1"):
        Budget(x0=0.5, x1=0.2, n=10)


@pytest.mark.parametrize("min_distance", [8.0, 0.0])
def test_redetection_keeps_min_distance_to_live_tracks(image: Image, min_distance: float) -> None:
    policy = Redetect(max_features=400, min_ratio=0.9, min_tracks=0, min_distance_px=min_distance)
    tracker = Tracker(ShiTomasiDetector(ShiTomasiConfig()), DropBand(-1.0), policy)
    tracker.step(frame(image))
    tracker.flow = DropBand(W / 2)  # half the tracks die: re-detection everywhere
    tracker.step(frame(image, 1))
    t = tracker.tracks
    old = t.ages > 0
    assert old.any() and (~old).any()
    d = np.linalg.norm(t.points[~old][:, None, :] - t.points[old][None, :, :], axis=2).min(axis=1)
    if min_distance > 0:
        # disc of radius r around the rounded track, tested at the rounded new point
        assert d.min() >= min_distance - 1.5
    else:
        assert d.min() < 1.0  # without the mask the same corners come back: duplicates


def test_distance_mask_blanks_a_disc_per_track() -> None:
    tracker = Tracker(GridPoints(GridConfig()), PyrLK(PyrLKConfig()), Redetect(min_distance_px=6))
    mask = tracker.distance_mask((H, W), np.array([[100.2, 50.7], [639.0, 479.0]]))
    assert mask[51, 100] == 0 and mask[51, 106] == 0 and mask[51, 108] == 255
    assert mask[479, 639] == 0 and mask[0, 0] == 255
    assert (mask == 0).sum() < 2 * np.pi * 7**2
