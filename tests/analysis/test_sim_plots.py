"""Run plots (tauframe.analysis.plots): what is drawn from a run directory, and bad input."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import pytest

from tauframe.analysis.plots import plot_run
from tauframe.errors import DataError

HEADER = "frame,t,phase,law,v,u,tau_l,tau_true_l,tau_r,x,y,yaw"


def _run_dir(tmp_path: Path, with_pose: bool = True) -> Path:
    rows = [HEADER]
    for k in range(40):
        phase = "sense" if k % 10 < 6 else "act"
        u = 0.0 if phase == "sense" else 0.2
        pose = f"{0.05 * k},{0.01 * k},0.0" if with_pose else ",,"
        tau = "" if k == 0 else f"{5 - 0.05 * k:.3f}"
        rows.append(f"{k},{k / 10},{phase},balance,0.5,{u},{tau},{5 - 0.05 * k},99,{pose}")
    (tmp_path / "frames.csv").write_text("\n".join(rows) + "\n")
    summary = {
        "outcome": "goal",
        "centering_rms_m": 0.05,
        "platform": {
            "world": "corridor",
            "walls": [[-2, 1.0, 10, 1.0], [-2, -1.0, 10, -1.0]],
            "wall_thickness_m": 0.1,
            "goal": [[8, 1], [8, -1]],
            "centreline": [[0, 0], [8, 0]],
        },
    }
    (tmp_path / "summary.json").write_text(json.dumps(summary))
    return tmp_path


def test_plots_write_trajectory_tau_and_commands(tmp_path: Path) -> None:
    files = plot_run(_run_dir(tmp_path))
    assert [f.name for f in files] == ["trajectory.png", "tau.png", "commands.png"]
    for f in files:
        img = cv2.imread(str(f))
        assert img is not None and img.shape[0] > 200 and img.std() > 5  # drawn, not blank


def test_plots_without_poses_skip_the_trajectory(tmp_path: Path) -> None:
    files = plot_run(_run_dir(tmp_path, with_pose=False))
    assert [f.name for f in files] == ["tau.png", "commands.png"]
    (tmp_path / "summary.json").unlink()  # a run killed before its summary: still plots
    assert len(plot_run(tmp_path)) == 2


def test_plots_bad_run_directory(tmp_path: Path) -> None:
    with pytest.raises(DataError, match=r"no frames.csv"):
        plot_run(tmp_path)
    _run_dir(tmp_path)
    (tmp_path / "summary.json").write_text("{not json")
    with pytest.raises(DataError, match=r"summary.json: not JSON"):
        plot_run(tmp_path)
    (tmp_path / "frames.csv").write_text(HEADER + "\n")
    (tmp_path / "summary.json").write_text("{}")
    assert plot_run(tmp_path) == []  # no frames: nothing to draw
