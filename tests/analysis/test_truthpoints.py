"""The independent truth of ``eval-tau`` on sequences with poses: the evaluator's own
corners, tracked and triangulated with the poses (issue 13, item 4)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest

from tauframe.analysis.truthpoints import CornerTruth
from tauframe.cli import main
from tauframe.core.synthetic import PlaneScene
from tauframe.core.types import CameraModel, Roi


def test_corner_truth_depths_match_the_plane() -> None:
    """A wall 8 m ahead, approached at 1 m/s while turning: every triangulated corner
    has the plane's depth in the current frame, and a ROI's points lie in it."""
    scene = PlaneScene(fps=10, z0=8.0, v=1.0, yaw_rate=0.2, seed=3)
    frames = list(scene.frames(7))
    truth = CornerTruth(frames[0].camera, views=5)
    poses = []
    for f in frames:
        assert f.truth is not None and f.truth.T_world_cam is not None
        poses.append(f.truth.T_world_cam[:3])
        truth.step(f.index, f.image, poses)
    last = frames[-1].truth
    assert last is not None and last.depth is not None
    assert len(truth.points) > 200
    xi, yi = np.rint(truth.points).astype(int).T
    want = last.depth[np.clip(yi, 0, 479), np.clip(xi, 0, 639)]
    error = np.abs(truth.depths / want - 1)  # 0.4 m of baseline at 7 m, forward motion
    assert float(np.median(error)) < 0.01 and float(np.percentile(error, 90)) < 0.06
    near = truth.points + 2.0  # 2.8 px from the corners
    got = truth.depth_at(near)
    xi, yi = np.rint(near).astype(int).T
    plane = last.depth[np.clip(yi, 0, 479), np.clip(xi, 0, 639)]
    assert float(np.median(np.abs(got / plane - 1))) < 0.01
    assert np.isnan(truth.depth_at(np.array([[-100.0, -100.0]]))[0])  # nothing near
    inside = truth.in_roi(Roi("r", 440, 160, 560, 320))
    assert len(inside) > 3 and float(np.median(np.abs(inside / last.depth[240, 500] - 1))) < 0.02
    # the centre, where forward motion gives no parallax, has few or no points
    assert len(truth.in_roi(Roi("c", 300, 220, 340, 260))) < len(inside) / 4


def test_evaltau_reports_the_independent_truth_with_poses(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    scene = PlaneScene(fps=10, z0=8.0, v=1.0, seed=2)
    (tmp_path / "image_0").mkdir()
    cam = scene.camera
    P0 = [cam.fx, 0, cam.cx, 0, 0, cam.fy, cam.cy, 0, 0, 0, 1, 0]
    (tmp_path / "calib.txt").write_text("P0: " + " ".join(map(str, P0)) + "\n")
    lines = []
    for f in scene.frames(9):
        cv2.imwrite(str(tmp_path / "image_0" / f"{f.index:06d}.png"), f.image)
        assert f.truth is not None and f.truth.T_world_cam is not None
        lines.append(" ".join(f"{v:.12e}" for v in f.truth.T_world_cam[:3].ravel()))
    (tmp_path / "poses.txt").write_text("\n".join(lines) + "\n")
    assert main(["eval-tau", str(tmp_path), "--json"]) == 0
    r: dict[str, Any] = json.loads(capsys.readouterr().out)
    ind, second = r, r["self_consistent"]  # the independent truth is the figure
    assert ind["truth"] == "corners" and ind["n"] > 500 and second["truth"] == "poses"
    assert abs(ind["median_ratio"] - 1) < 0.05 and abs(second["median_ratio"] - 1) < 0.05
    values = [s["value_ratio"] for s in ind["per_roi"].values() if s["value_ratio"] is not None]
    assert len(values) == 5 and all(0.9 <= v <= 1.1 for v in values)
    # the conditioning rule it used, and how much of each ROI's estimates it covers
    assert ind["parallax_ratio"] == 3.0 and ind["min_parallax_deg"] == 0.0
    cover = [s["truth_coverage"] for s in ind["per_roi"].values()]
    assert all(c is not None and 0.5 < c <= 1.0 for c in cover), cover
    assert main(["eval-tau", str(tmp_path)]) == 0  # the table: both truths, labelled
    out = capsys.readouterr().out
    assert "the evaluator's own corners" in out and "second number" in out


def _forward_tracks(
    rng: np.random.Generator, n: int = 400, noise_px: float = 0.1
) -> tuple[CornerTruth, list[np.ndarray], np.ndarray]:
    """Static points 15-100 m ahead within 80 px of the focus of expansion (KITTI's
    camera, 1 m forward per frame): the centre ROI's geometry on a road. Returns a
    CornerTruth holding their 5-view tracks (``noise_px`` of tracking noise), the poses
    and the points' true depth in the last frame."""
    cam = CameraModel(718.856, 718.856, 607.19, 185.22, 1241, 376)
    poses = [np.hstack([np.eye(3), np.array([[0.0], [0.0], [float(k)]])]) for k in range(5)]
    offset = rng.uniform(-80, 80, (n, 2))
    Z = np.exp(rng.uniform(np.log(15.0), np.log(100.0), n))  # depth in the last frame
    X = np.column_stack([offset[:, 0] / cam.fx * Z, offset[:, 1] / cam.fy * Z, Z + 4.0])
    truth = CornerTruth(cam, views=5)
    for x, y, z in X:  # camera k sits k m along z
        seen = [
            np.array([cam.fx * x / (z - k) + cam.cx, cam.fy * y / (z - k) + cam.cy])
            for k in range(5)
        ]
        truth.tracks.append([(k, p + rng.normal(0, noise_px, 2)) for k, p in enumerate(seen)])
    return truth, poses, Z


def test_corner_truth_keeps_the_far_points_a_fixed_parallax_angle_drops() -> None:
    """Near the focus of expansion a fixed 0.5 deg parallax keeps only the near points
    (parallax ~ baseline x angle off the FOE / depth), so a ROI's truth is made of its
    near part; the test against the point's own residual keeps far points too, with
    their depth within a few percent, and still refuses a point right at the FOE."""
    truth, poses, Z = _forward_tracks(np.random.default_rng(5))
    truth._triangulate(4, poses)
    assert len(truth.points) > 0.7 * len(Z)
    got = truth.depth_at(truth.points)
    # each kept point's depth against its own truth (nearest track end)
    ends = np.array([t[-1][1] for t in truth.tracks])
    idx = np.argmin(((truth.points[:, None, :] - ends[None]) ** 2).sum(axis=2), axis=1)
    err = truth.depths / Z[idx] - 1
    assert abs(float(np.median(err))) < 0.01 and float(np.percentile(np.abs(err), 90)) < 0.1
    far = Z[idx] > 50
    assert far.sum() > 0.3 * (Z > 50).sum() and abs(float(np.median(err[far]))) < 0.03
    assert np.isfinite(got).all()
    old = CornerTruth(truth.camera, views=5, min_parallax_deg=0.5, min_parallax_ratio=0.0)
    old.tracks = truth.tracks
    old._triangulate(4, poses)
    kept_far = (old.depths > 50).sum()
    assert len(old.points) < 0.5 * len(truth.points) and kept_far < 0.1 * (Z > 50).sum()
    # a point on the focus of expansion has no parallax at all: never a truth
    at_foe = [(k, np.array([607.19, 185.22])) for k in range(5)]
    truth.tracks = [at_foe]
    truth._triangulate(4, poses)
    assert len(truth.points) == 0
