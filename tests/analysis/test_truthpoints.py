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
from tauframe.core.types import Roi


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
    assert main(["eval-tau", str(tmp_path)]) == 0  # the table: both truths, labelled
    out = capsys.readouterr().out
    assert "the evaluator's own corners" in out and "second number" in out
