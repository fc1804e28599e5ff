"""``tauframe eval-tau``: synthetic KITTI-style folders with exact truth, error lines,
and the measured ratios on the real recordings in ../shared/data."""

from __future__ import annotations

import functools
import json
import re
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest

from tauframe.cli import main
from tauframe.core.synthetic import PlaneScene

CH8_CAMERA = "718.856,718.856,607.1928,185.2157"  # README of ../shared/data
CH8 = ["--camera", CH8_CAMERA, "--baseline", "0.573"]


def write_sequence(folder: Path, scene: PlaneScene, n: int, poses: bool, depth: bool) -> None:
    """A KITTI-style folder of a PlaneScene: image_0/, calib.txt, and poses.txt and/or a
    frame-0 depth.npy."""
    (folder / "image_0").mkdir(parents=True)
    cam = scene.camera
    P0 = [cam.fx, 0, cam.cx, 0, 0, cam.fy, cam.cy, 0, 0, 0, 1, 0]
    (folder / "calib.txt").write_text("P0: " + " ".join(f"{v:.12e}" for v in P0) + "\n")
    lines = []
    for frame in scene.frames(n):
        cv2.imwrite(str(folder / "image_0" / f"{frame.index:06d}.png"), frame.image)
        assert frame.truth is not None and frame.truth.T_world_cam is not None
        lines.append(" ".join(f"{v:.12e}" for v in frame.truth.T_world_cam[:3].ravel()))
        if depth and frame.index == 0:
            np.save(folder / "depth.npy", frame.truth.depth)
    if poses:
        (folder / "poses.txt").write_text("\n".join(lines) + "\n")


def eval_tau(capsys: pytest.CaptureFixture[str], *args: str) -> dict[str, Any]:
    assert main(["eval-tau", *args, "--json"]) == 0
    out = capsys.readouterr().out
    assert out.count("\n") == 1  # one JSON object
    report: dict[str, Any] = json.loads(out)
    return report


def test_evaltau_poses_folder_straight(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    write_sequence(tmp_path, PlaneScene(fps=10, z0=8.0, v=1.0), 8, poses=True, depth=False)
    report = eval_tau(capsys, str(tmp_path))
    # with poses the figure is the independent truth; the tracks' own is second
    assert report["truth"] == "corners" and abs(report["median_ratio"] - 1) < 0.05
    assert report["n_no_truth"] == report["n_tau"] - report["n"]
    r = report["self_consistent"]
    assert r["truth"] == "poses" and report["frames"] == 8
    assert r["n"] > 1000 and abs(r["median_ratio"] - 1) < 0.03
    assert report["speed_m_per_frame"] == pytest.approx(0.1, rel=1e-6)
    assert set(r["per_roi"]) == {"fl", "l", "c", "r", "fr"} == set(report["per_roi"])
    assert sum(s["n"] for s in r["per_roi"].values()) <= r["n"]
    assert "self_consistent" not in r and report["n_rejected"] == 0


def test_evaltau_poses_folder_turning_needs_derotation(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    write_sequence(tmp_path, PlaneScene(fps=10, z0=8.0, v=1.0, yaw_rate=0.3), 8, True, False)
    raw = eval_tau(capsys, str(tmp_path))
    derotated = eval_tau(capsys, str(tmp_path), "--set", "tau.derotate=true")
    assert raw["self_consistent"]["median_ratio"] < 0.5
    assert abs(derotated["self_consistent"]["median_ratio"] - 1) < 0.05
    assert derotated["motion"][0]["rotation_deg"] == pytest.approx(np.degrees(0.03), rel=1e-3)


def test_evaltau_depth_folder_estimates_motion_by_pnp(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    write_sequence(tmp_path, PlaneScene(fps=10, z0=8.0, v=1.0), 6, poses=False, depth=True)
    r = eval_tau(capsys, str(tmp_path))
    assert r["truth"] == "pnp+depth"
    forward = [m["forward_m"] for m in r["motion"]]
    assert forward == pytest.approx([0.1] * 5, rel=0.02)
    assert abs(r["median_ratio"] - 1) < 0.03
    assumed = eval_tau(capsys, str(tmp_path), "--speed", "0.1")
    assert assumed["truth"] == "speed+depth" and assumed["speed_m_per_frame"] == 0.1
    assert assumed["median_ratio"] == pytest.approx(r["median_ratio"], abs=0.01)


def test_evaltau_table_output(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    write_sequence(tmp_path, PlaneScene(fps=10, z0=8.0, v=1.0), 3, poses=True, depth=False)
    assert main(["eval-tau", str(tmp_path), "--set", "rois.type=bands"]) == 0
    out = capsys.readouterr().out
    assert "median ratio" in out and "b0" not in out and "fl" in out  # 5 bands: paper names


def write_images(folder: Path, n: int = 3) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    for frame in PlaneScene(width=64, height=48).frames(n):
        cv2.imwrite(str(folder / f"{frame.index:06d}.png"), frame.image)


@pytest.mark.parametrize(
    ("setup", "args", "message"),
    [
        ("none", [], r"no such folder"),
        ("images", [], r"no calib\.txt; give the intrinsics with --camera FX,FY,CX,CY"),
        ("images", ["--camera", "500,500,32,24"], r"no poses\.txt and no disparity\.png"),
        ("images", ["--camera", "500,500,32"], r"--camera: expected FX,FY,CX,CY"),
        ("disparity", ["--camera", "500,500,32,24"], r"disparity\.png: .*give --baseline"),
        ("poses", ["--camera", "500,500,32,24", "--speed", "1"], r"--speed: .* has poses\.txt"),
        ("poses", ["--camera", "500,500,32,24", "--views", "1"], r"--views: at least 2"),
        ("poses", ["--camera", "500,500,32,24", "--set", "tau.form=back"], r"tau\.form"),
        ("short", ["--camera", "500,500,32,24"], r"poses\.txt: 2 entries for 3 images"),
        (
            "poses",
            ["--camera", "500,500,32,24", "--set", "rois.estimator_rois=[zz]"],
            r"rois\.estimator_rois: ROI 'zz' is not in the layout",
        ),
        (
            "poses",
            ["--camera", "500,500,32,24", "--parallax-ratio", "-1"],
            r"--parallax-ratio and --min-parallax-deg must be >= 0",
        ),
    ],
)
def test_evaltau_errors_are_one_line(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    setup: str,
    args: list[str],
    message: str,
) -> None:
    folder = tmp_path / "seq"
    if setup != "none":
        write_images(folder)
    pose = "1 0 0 0 0 1 0 0 0 0 1 0\n"
    if setup == "disparity":
        cv2.imwrite(str(folder / "disparity.png"), np.full((48, 64), 10, np.uint8))
    if setup in ("poses", "short"):
        (folder / "poses.txt").write_text(pose * (3 if setup == "poses" else 2))
    assert main(["eval-tau", str(folder), *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith("tauframe: error: ")
    assert re.search(message, err[0]), err[0]


def test_evaltau_bad_calib_is_one_line_naming_calib_txt(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """calib.txt is read as the replay reads it: a negative focal length (which would
    flip every tau's sign) is refused naming the file and its line."""
    folder = tmp_path / "seq"
    write_images(folder)
    (folder / "poses.txt").write_text("1 0 0 0 0 1 0 0 0 0 1 0\n" * 3)
    (folder / "calib.txt").write_text("P0: -718 0 32 0 0 718 24 0 0 0 1 0\n")
    assert main(["eval-tau", str(folder)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith("tauframe: error: ")
    assert f"{folder / 'calib.txt'}:1: P0: fx = -718" in err[0], err[0]


# --- the real recordings -----------------------------------------------------------


@functools.cache
def cached(*args: str) -> dict[str, Any]:
    """One evaluation per argument list (the turning sequence takes ~2 s)."""
    from tauframe.analysis.evaltau import evaluate, perception_config
    from tauframe.analysis.groundtruth import load_sequence
    from tauframe.extend.manager import load_registry

    path = Path(args[0])
    opts = dict(zip(args[1::2], args[2::2], strict=True))
    registry = load_registry()
    sets = [v for k, v in zip(args[1::2], args[2::2], strict=True) if k == "--set"]
    config = perception_config(None, sets, path, registry)
    seq = load_sequence(path, opts.get("--camera"), float(opts.get("--baseline", 0)) or None)
    max_frames = int(opts["--max-frames"]) if "--max-frames" in opts else None
    speed = float(opts["--speed"]) if "--speed" in opts else None
    return evaluate(seq, config, registry, speed=speed, max_frames=max_frames)


def spread(report: dict[str, Any]) -> float:
    medians = [s["median_ratio"] for s in report["per_roi"].values()]
    return float(max(medians) / min(medians))


@pytest.mark.data
def test_evaltau_kitti_forward_frame1_within_10pct(shared_data: Path) -> None:
    """The issue's check: frame 0 -> 1, disparity depth, PnP speed, seed pipeline."""
    path = str(shared_data / "kitti_forward_ch8")
    r = cached(path, *CH8, "--max-frames", "2")
    assert 0.9 <= r["median_ratio"] <= 1.1 and r["n"] > 300
    assert 0.70 <= r["speed_m_per_frame"] <= 0.78  # README: ~0.74 m/frame
    # ... but only by cancellation: ~0.2 deg/frame of yaw skews left against right
    assert spread(r) > 3
    assumed = cached(path, *CH8, "--max-frames", "2", "--speed", "0.74")  # README's speed
    assert assumed["truth"] == "speed+depth" and 0.9 <= assumed["median_ratio"] <= 1.1


@pytest.mark.data
def test_evaltau_kitti_forward_all_frames_needs_derotation(shared_data: Path) -> None:
    path = str(shared_data / "kitti_forward_ch8")
    raw = cached(path, *CH8)
    derotated = cached(path, *CH8, "--set", "tau.derotate=true")
    assert [m["frame"] for m in derotated["motion"]] == [1, 2, 3, 4, 5]
    assert all(m["rotation_deg"] < 0.5 for m in derotated["motion"])
    assert 0.9 <= derotated["median_ratio"] <= 1.1 and derotated["n"] > 1000
    assert spread(derotated) < 1.3
    assert raw["median_ratio"] > derotated["median_ratio"] + 0.05 and spread(raw) > 3


@pytest.mark.data
@pytest.mark.slow
def test_evaltau_kitti_turn_derotation_fixes_tau(shared_data: Path) -> None:
    path = str(shared_data / "kitti_turn_seq")
    raw = cached(path)
    derotated = cached(path, "--set", "tau.derotate=true")
    assert raw["median_ratio"] < 0.3  # rotational flow dominates
    # the figure: the independent truth (the evaluator's corners); then the tracks' own
    assert derotated["truth"] == "corners" and derotated["n"] > 5000
    assert 0.8 <= derotated["median_ratio"] <= 1.2
    assert all(0.8 <= s["median_ratio"] <= 1.2 for s in derotated["per_roi"].values())
    second = derotated["self_consistent"]
    assert 0.8 <= second["median_ratio"] <= 1.2 and second["n"] > 10000
    assert all(0.8 <= s["median_ratio"] <= 1.2 for s in second["per_roi"].values())
    radial = cached(path, "--set", "tau.derotate=true", "--set", "tau.type=radial")
    assert 0.8 <= radial["median_ratio"] <= 1.2
