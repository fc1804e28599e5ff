"""The tracker: re-detection order (the reference code's bug), velocities from
timestamps, ids, and what it does with malformed or discontinuous input."""

from __future__ import annotations

import numpy as np
import pytest
from tauframe.plugins.detectors.fast import FastConfig, FastDetector
from tauframe.plugins.detectors.orb import OrbConfig, OrbDetector
from tauframe.plugins.flow.pyrlk import PyrLK, PyrLKConfig

from tauframe.config.settings import Redetect
from tauframe.core.synthetic import PlaneScene, make_texture
from tauframe.core.tracker import Tracker
from tauframe.core.types import BoolArray, FloatArray, Frame, Image
from tauframe.errors import PluginError

W, H = 320, 240


class SpyFlow:
    """Real pyrlk, recording which image pair and which points each call received."""

    name = "spy"
    Config = PyrLKConfig

    def __init__(self, index_of: dict[int, int]) -> None:
        self.inner = PyrLK(PyrLKConfig())
        self.index_of = index_of  # id(image) -> frame index
        self.calls: list[tuple[int, int, FloatArray]] = []

    def track(self, prev: Image, image: Image, pts: FloatArray) -> tuple[FloatArray, BoolArray]:
        self.calls.append((self.index_of[id(prev)], self.index_of[id(image)], pts.copy()))
        return self.inner.track(prev, image, pts)


def test_tracker_tracks_new_features_first_from_their_detection_frame() -> None:
    """A feature found in frame k gets its first flow k -> k+1, never k-1 -> k."""
    scene = PlaneScene(width=W, height=H, v=8.0)  # fast approach: tracks leave, re-detection
    frames = list(scene.frames(24))
    spy = SpyFlow({id(f.image): f.index for f in frames})
    policy = Redetect(max_features=200, min_ratio=0.9, min_tracks=0)
    tracker = Tracker(OrbDetector(OrbConfig()), spy, policy)
    born: dict[int, tuple[int, FloatArray]] = {}  # id -> (frame detected in, position)
    first_prev: dict[int, int] = {}  # id -> prev frame of its first flow call
    redetections = 0
    for f in frames:
        before = tracker.tracks
        n_calls = len(spy.calls)
        flow, redetected = tracker.step(f)
        redetections += redetected
        if len(spy.calls) > n_calls:
            prev_index, index, pts = spy.calls[-1]
            assert (prev_index, index) == (f.index - 1, f.index)
            np.testing.assert_array_equal(pts, before.points)  # call order = before.ids
            for tid in before.ids.tolist():
                first_prev.setdefault(tid, prev_index)
        # this frame's flow only carries tracks that existed before the frame
        assert set(flow.ids.tolist()) <= set(before.ids.tolist())
        for i, tid in enumerate(flow.ids.tolist()):
            if born[tid][0] == f.index - 1:  # its first flow starts where it was found
                np.testing.assert_array_equal(flow.points0[i], born[tid][1])
        t = tracker.tracks
        old = set(before.ids.tolist())
        for i, tid in enumerate(t.ids.tolist()):
            if tid not in old:
                born[tid] = (f.index, t.points[i].copy())
                assert t.ages[i] == 0
    assert redetections >= 3 and len(first_prev) > 200  # > the first detection alone
    late = {tid: (born[tid][0], prev) for tid, prev in first_prev.items() if prev != born[tid][0]}
    assert not late


def test_tracker_velocities_use_the_timestamps_not_a_frame_rate() -> None:
    scene = PlaneScene(width=W, height=H, v=0.0, v_lateral=3.0)
    true_vx = -scene.camera.fx * 3.0 / scene.z0  # px/s, whatever the spacing of frames
    times = [0.0, 0.03, 0.1, 0.13, 0.21, 0.24, 0.33]  # 1.1 to 3.4 px between frames
    tracker = Tracker(FastDetector(FastConfig()), PyrLK(PyrLKConfig()), Redetect(min_tracks=0))
    dts, medians = [], []
    for t in times:
        frame = next(scene.frames(1, t0=t))
        flow, _ = tracker.step(frame)
        if len(flow):
            dts.append(flow.dt)
            medians.append(float(np.median(flow.velocities[:, 0])))
            assert np.abs(np.median(flow.velocities[:, 1])) < 1.0
    np.testing.assert_allclose(dts, np.diff(times), rtol=1e-9)
    np.testing.assert_allclose(medians, true_vx, rtol=0.02)


def test_tracker_ids_are_unique_and_ages_count_frames() -> None:
    scene = PlaneScene(width=W, height=H, v=5.0)
    tracker = Tracker(
        FastDetector(FastConfig()),
        PyrLK(PyrLKConfig()),
        Redetect(max_features=150, min_ratio=0.95, min_tracks=0),
    )
    seen: set[int] = set()
    ages: dict[int, int] = {}
    for f in scene.frames(10):
        tracker.step(f)
        t = tracker.tracks
        assert len(set(t.ids.tolist())) == len(t)
        for tid, age in zip(t.ids.tolist(), t.ages.tolist(), strict=True):
            assert age == (ages[tid] + 1 if tid in ages else 0)
            ages[tid] = age
        seen |= set(t.ids.tolist())
    assert len(seen) > 150  # re-detection added features, under new ids


def test_tracker_steady_state_does_not_redetect() -> None:
    scene = PlaneScene(width=W, height=H, v=0.5)
    tracker = Tracker(OrbDetector(OrbConfig()), PyrLK(PyrLKConfig()), Redetect(max_features=200))
    flags = [tracker.step(f)[1] for f in scene.frames(8)]
    assert flags == [True] + [False] * 7


def test_tracker_non_increasing_time_moves_tracks_but_gives_no_flow() -> None:
    img = make_texture(W, H, 4)
    cam = PlaneScene(width=W, height=H).camera
    tracker = Tracker(FastDetector(FastConfig()), PyrLK(PyrLKConfig()), Redetect(min_tracks=0))
    tracker.step(Frame(0, 1.0, img, cam))
    flow, _ = tracker.step(Frame(1, 1.0, img, cam))
    assert len(flow) == 0 and len(tracker.tracks) > 0
    flow, _ = tracker.step(Frame(2, 1.1, img, cam))
    assert len(flow) > 0 and np.abs(flow.velocities).max() < 1.0


def test_tracker_restarts_when_the_frame_size_changes() -> None:
    small = PlaneScene(width=W, height=H)
    big = PlaneScene(width=2 * W, height=2 * H)
    tracker = Tracker(FastDetector(FastConfig()), PyrLK(PyrLKConfig()), Redetect())
    tracker.step(next(small.frames(1)))
    old = set(tracker.tracks.ids.tolist())
    flow, redetected = tracker.step(next(big.frames(1, t0=0.1)))
    assert len(flow) == 0 and redetected
    assert not old & set(tracker.tracks.ids.tolist())


class BadFlow:
    name = "bad"
    Config = PyrLKConfig

    def track(self, prev: Image, image: Image, pts: FloatArray) -> tuple[FloatArray, BoolArray]:
        return pts[:-1], np.ones(len(pts) - 1, bool)


def test_tracker_names_a_flow_stage_returning_wrong_shapes() -> None:
    scene = PlaneScene(width=W, height=H)
    tracker = Tracker(FastDetector(FastConfig()), BadFlow(), Redetect())
    frames = scene.frames(2)
    tracker.step(next(frames))
    with pytest.raises(PluginError, match=r"flow 'bad': track\(\) returned points"):
        tracker.step(next(frames))


class FarDetector:
    name = "far"
    Config = FastConfig

    def detect(self, image: Image, mask: Image | None, max_points: int) -> FloatArray:
        return np.array([[5.0, 5.0], [-3.0, 4.0], [1e6, 2.0], [np.nan, 1.0], [6.0, 6.0]])


def test_tracker_drops_detections_outside_the_image_or_the_mask() -> None:
    img = make_texture(W, H, 4)
    cam = PlaneScene(width=W, height=H).camera
    tracker = Tracker(FarDetector(), PyrLK(PyrLKConfig()), Redetect(max_features=4))
    tracker.step(Frame(0, 0.0, img, cam))
    np.testing.assert_array_equal(tracker.tracks.points, [[5.0, 5.0], [6.0, 6.0]])
