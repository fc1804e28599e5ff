"""Flow stages on synthetic frames with exactly known motion.

A fronto-parallel plane seen by a camera moving sideways moves every pixel by the
same amount, fx * v_lateral * dt / Z (a pure shift); moving forward, it scales the
image about the principal point by Z0 / Z1. Both are exact, so errors are the flow
stage's, not the ground truth's.
"""

from __future__ import annotations

import numpy as np
import pytest
from tauframe.plugins.detectors.grid import GridConfig, GridPoints
from tauframe.plugins.detectors.shi_tomasi import ShiTomasiConfig, ShiTomasiDetector
from tauframe.plugins.flow.farneback import Farneback, FarnebackConfig, sample
from tauframe.plugins.flow.pyrlk import PyrLK, PyrLKConfig
from tauframe.plugins.tau.magnitude import MagnitudeConfig, MagnitudeTau

from tauframe.config.settings import Redetect
from tauframe.core.synthetic import PlaneScene, make_texture
from tauframe.core.tracker import Tracker
from tauframe.core.types import FloatArray, Frame

W, H = 320, 240
V_LATERAL = 1.5  # m/s sideways at Z = 12 m, 30 Hz: about 0.95 px per frame at 320x240


def corners(frame: Frame) -> FloatArray:
    return ShiTomasiDetector(ShiTomasiConfig()).detect(frame.image, None, 300)


@pytest.fixture(scope="module")
def shift_pair() -> tuple[Frame, Frame, FloatArray]:
    scene = PlaneScene(width=W, height=H, v=0.0, v_lateral=V_LATERAL)
    f0, f1 = scene.frames(2)
    shift = np.array([-scene.camera.fx * V_LATERAL / scene.fps / scene.z0, 0.0])
    return f0, f1, shift


FLOWS = {
    "pyrlk": lambda: PyrLK(PyrLKConfig()),
    "farneback": lambda: Farneback(FarnebackConfig()),
}


@pytest.mark.parametrize("name", sorted(FLOWS))
def test_flow_recovers_a_pure_shift(name: str, shift_pair: tuple[Frame, Frame, FloatArray]) -> None:
    f0, f1, shift = shift_pair
    pts = corners(f0)
    new, valid = FLOWS[name]().track(f0.image, f1.image, pts)
    assert valid.mean() > 0.95
    err = np.abs(new[valid] - pts[valid] - shift).max(axis=1)
    # measured: median ~0.005 px, 90th percentile ~0.02 px for both
    assert np.median(err) < 0.02
    assert np.percentile(err, 90) < 0.05


def test_flow_farneback_and_pyrlk_agree_on_an_approach() -> None:
    """Tolerance: median 0.05 px, 90th percentile 0.15 px between the two, and each
    within 0.1 px (90th percentile) of the exact expansion."""
    scene = PlaneScene(width=W, height=H, v=3.0)
    frames = list(scene.frames(7))
    a, b = frames[5], frames[6]
    pts = corners(a)
    lk, lk_ok = PyrLK(PyrLKConfig()).track(a.image, b.image, pts)
    fb, fb_ok = Farneback(FarnebackConfig()).track(a.image, b.image, pts)
    ok = lk_ok & fb_ok
    assert ok.mean() > 0.9
    diff = np.abs(lk[ok] - fb[ok]).max(axis=1)
    assert np.median(diff) < 0.05 and np.percentile(diff, 90) < 0.15
    c = np.array([scene.camera.cx, scene.camera.cy])
    exact = c + (pts - c) * (scene.z0 - scene.v * a.t) / (scene.z0 - scene.v * b.t)
    for got in (lk, fb):
        assert np.percentile(np.abs(got[ok] - exact[ok]).max(axis=1), 90) < 0.1


def test_flow_pyrlk_forward_backward_check_rejects_unrelated_images() -> None:
    a, b = make_texture(W, H, 1), make_texture(W, H, 2)
    pts = ShiTomasiDetector(ShiTomasiConfig()).detect(a, None, 200)
    _, plain = PyrLK(PyrLKConfig(fb_max_px=None)).track(a, b, pts)
    _, checked = PyrLK(PyrLKConfig(fb_max_px=1.0)).track(a, b, pts)
    assert plain.mean() > 0.5  # LK's own status accepts most of these wrong matches
    assert checked.mean() < 0.1
    assert not (checked & ~plain).any()


@pytest.mark.parametrize("name", sorted(FLOWS))
def test_flow_handles_no_points(name: str) -> None:
    img = make_texture(W, H, 3)
    new, valid = FLOWS[name]().track(img, img, np.zeros((0, 2)))
    assert new.shape == (0, 2) and valid.shape == (0,) and valid.dtype == bool


def test_farneback_sample_is_exact_bilinear() -> None:
    ys, xs = np.mgrid[0:40, 0:50].astype(np.float64)
    field = np.stack([0.3 * xs - 0.1 * ys + 2.0, 0.05 * xs * 0 + 0.2 * ys], axis=2)
    pts = np.array([[0.0, 0.0], [12.25, 7.75], [49.0, 39.0], [48.5, 38.99]])
    got = sample(field, pts)
    want = np.stack([0.3 * pts[:, 0] - 0.1 * pts[:, 1] + 2.0, 0.2 * pts[:, 1]], axis=1)
    np.testing.assert_allclose(got, want, atol=1e-12)


def test_farneback_marks_points_outside_the_image_invalid() -> None:
    img = make_texture(W, H, 3)
    pts = np.array([[10.0, 10.0], [-1.0, 5.0], [W + 0.5, 10.0], [np.nan, 3.0]])
    _, valid = Farneback(FarnebackConfig()).track(img, img, pts)
    assert valid.tolist() == [True, False, False, False]


def test_farneback_on_a_grid_gives_tau_without_a_detector() -> None:
    """Dense flow sampled on grid points: the tau of an approach, no corners needed."""
    scene = PlaneScene(width=W, height=H, v=2.0)
    tracker = Tracker(
        GridPoints(GridConfig(spacing_px=20)),
        Farneback(FarnebackConfig()),
        Redetect(max_features=500, min_tracks=0),
    )
    tau = MagnitudeTau(MagnitudeConfig())
    for frame in scene.frames(4):
        flow, _ = tracker.step(frame)
    assert len(flow) > 100
    field = tau.estimate(flow, frame.camera, None)
    true_tau = (scene.z0 - scene.v * frame.t) / scene.v
    far = np.hypot(*(field.points - [scene.camera.cx, scene.camera.cy]).T) > 40
    assert abs(np.median(field.tau[far]) / true_tau - 1) < 0.05
