"""``eval-tau`` on TUM RGB-D folders: the replay's frames and omega, depth-map truth
independent of the tracks, and the "no approach" fraction of ROI readings; the
shared rotation-only excerpt (issue 13, item 6)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from support.recordings import write_tum

from tauframe.analysis.evaltau import EvalOptions, eval_tau_command
from tauframe.core.synthetic import PlaneScene
from tauframe.errors import UserError

ROOT = Path(__file__).resolve().parents[2]
SMALL = "120.0,120.0,80.0,60.0"  # the synthetic scene's camera (160x120, ~67 deg)


def evaluate(path: Path, capsys: pytest.CaptureFixture[str], **kw: Any) -> dict[str, Any]:
    assert eval_tau_command(path, EvalOptions(**kw), as_json=True) == 0
    report: dict[str, Any] = json.loads(capsys.readouterr().out)
    return report


def scene_folder(tmp_path: Path, scene: PlaneScene, frames: int = 12) -> Path:
    return write_tum(tmp_path / "tum", list(scene.frames(frames)), scene)


def test_evaltau_tum_approach_matches_the_depth_truth(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Driving at a wall 5 m away at 1 m/s: tau ~ 5 s everywhere, from the depth maps
    and the trajectory alone; no ROI says "no approach"."""
    scene = PlaneScene(width=160, height=120, fps=30.0, z0=5.0, v=1.0, seed=5)
    cam = scene.camera
    camera = f"{cam.fx},{cam.fy},{cam.cx},{cam.cy}"
    r = evaluate(scene_folder(tmp_path, scene), capsys, camera=camera, sets=("rois.min_count=3",))
    assert r["truth"] == "depth" and r["n"] > 200
    assert 0.9 <= r["median_ratio"] <= 1.1
    values = [s["value_ratio"] for s in r["per_roi"].values() if s["value_ratio"] is not None]
    assert values and all(0.8 <= v <= 1.25 for v in values)  # small image, r of a few px
    assert r["no_approach"] < 0.2


def test_evaltau_tum_rotation_only_derotation_removes_phantom_approach(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    scene = PlaneScene(width=160, height=120, fps=30.0, z0=5.0, v=0.0, yaw_rate=0.8, seed=6)
    cam = scene.camera
    folder = scene_folder(tmp_path, scene)
    opts: dict[str, Any] = {"camera": f"{cam.fx},{cam.fy},{cam.cx},{cam.cy}"}
    raw = evaluate(folder, capsys, **opts, sets=("rois.min_count=3",))
    derotated = evaluate(folder, capsys, **opts, sets=("rois.min_count=3", "tau.derotate=true"))
    assert raw["n"] == 0 and "no forward motion" in raw["truth"]  # v = 0: no finite truth
    assert raw["no_approach"] < 0.3  # yaw flow read as an approach
    assert derotated["no_approach"] > 0.8 > 0.3 > raw["no_approach"]
    assert [m["rotation_deg"] for m in derotated["motion"]][1] == pytest.approx(
        0.8 * 57.2958 / 30, rel=0.01
    )


def test_evaltau_tum_needs_the_replay_platform(tmp_path: Path) -> None:
    scene = PlaneScene(width=160, height=120, fps=30.0, z0=5.0, seed=5)
    folder = scene_folder(tmp_path, scene, frames=3)
    config = tmp_path / "c.yaml"
    config.write_text("version: 1\nplatform: {type: synthetic}\n")
    with pytest.raises(UserError, match=r"is a TUM or EuRoC folder, read by the replay platform"):
        eval_tau_command(folder, EvalOptions(config=str(config), camera=SMALL))


@pytest.mark.data
def test_evaltau_tum_rpy_excerpt_derotated_reads_no_approach(
    shared_data: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Issue 13, item 6: the hand-held Kinect rotating with (almost) no translation.
    The shipped perception (configs/replay_tum.yaml: radial, derotated with the
    motion capture's rate, min_snr 3) reads no approach in >= 90 % of ROI readings;
    the seed pipeline on raw flow reads phantom approach in most of them."""
    path = shared_data / "tum_fr1_rpy_f600-659"
    config = str(ROOT / "configs" / "replay_tum.yaml")
    shipped = evaluate(path, capsys, config=config)
    assert shipped["frames"] == 60 and shipped["no_approach"] >= 0.9  # measured 0.942
    seed_raw = evaluate(path, capsys)
    assert seed_raw["no_approach"] <= 0.5  # measured 0.390: phantom approach
    ungated = evaluate(path, capsys, config=config, sets=("tau.min_snr=0",))
    assert ungated["no_approach"] < 0.9  # derotation alone: 0.664 (see docs/perception.md)
