"""Reports (analysis.report, the sweep plots in analysis.plots): results tables from
run directories, the per-variant aggregate, tau errors, the HTML pages."""

from __future__ import annotations

import base64
import csv
import json
import re
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest

from tauframe.analysis.plots import tau_errors, tau_pairs
from tauframe.analysis.report import aggregate, collect, write_results
from tauframe.cli import main
from tauframe.errors import DataError

ROOT = Path(__file__).resolve().parents[2]
HEADER = "frame,t,phase,law,v,u,tau_l,tau_true_l,x,y,yaw"


def _run(folder: Path, summary: dict[str, Any] | None, n: int = 20, bias: float = 1.0) -> None:
    """A run directory: tau_l reads ``bias`` x the truth on sense frames and twice the
    truth on act frames (which turn: u = 0.3)."""
    folder.mkdir(parents=True)
    rows = [HEADER]
    for k in range(n):
        act = k % 4 == 3
        true = 10.0 - 0.1 * k
        per = true * (2.0 if act else bias)
        rows.append(
            f"{k},{k / 10},{'act' if act else 'sense'},balance,1.0,{0.3 if act else 0.0},"
            f"{per},{true},{0.1 * k},0,0"
        )
    (folder / "frames.csv").write_text("\n".join(rows) + "\n")
    if summary is not None:
        (folder / "summary.json").write_text(json.dumps(summary))


def _sweep_dir(tmp_path: Path) -> Path:
    """Two variants x three seeds; variant b's seed 2 failed."""
    runs = []
    for variant, times in (("a", [10.0, 12.0, 14.0]), ("b", [20.0, 22.0, None])):
        for seed, t in enumerate(times):
            name = f"{variant}/seed{seed:03d}"
            runs.append(
                {
                    "name": name,
                    "variant": variant,
                    "world": None,
                    "seed": seed,
                    "params": {"detector.type": variant},
                }
            )
            summary = (
                None
                if t is None
                else {
                    "frames": 20,
                    "sim_time_s": t,
                    "outcome": "goal" if t < 21 else "timeout",
                    "success": t < 21,
                    "law_counts": {"balance": 20},
                    "platform": {"walls": []},
                    "error": None,
                    "interrupted": False,
                }
            )
            _run(tmp_path / "runs" / name, summary)
            if t is None:
                (tmp_path / "runs" / name / "error.txt").write_text("Traceback\nDataError: no\n")
    manifest = {
        "sweep": "x.yaml",
        "description": "test sweep",
        "metrics": ["sim_time_s"],
        "runs": runs,
    }
    (tmp_path / "sweep.json").write_text(json.dumps(manifest))
    return tmp_path


def _images(page: str) -> list[np.ndarray]:
    found = re.findall(r'src="data:image/png;base64,([A-Za-z0-9+/=]+)"', page)
    return [cv2.imdecode(np.frombuffer(base64.b64decode(b), np.uint8), 1) for b in found]


def test_report_results_one_row_per_run_and_per_variant_stats(tmp_path: Path) -> None:
    sweep = _sweep_dir(tmp_path)
    rows = write_results(sweep)
    assert [r["status"] for r in rows] == ["ok"] * 5 + ["failed"]
    assert rows[-1]["error"] == "DataError: no"
    with (sweep / "results.csv").open(newline="") as fh:
        table = list(csv.DictReader(fh))
    assert table[0]["detector.type"] == "a" and table[0]["law_counts.balance"] == "20"
    assert table[4]["time_to_goal_s"] == ""  # a timeout has no time to goal
    a, b = aggregate(rows, ["sim_time_s"])
    assert a["sim_time_s"] == pytest.approx((12.0, 2.0, 3))  # mean, sample std, n
    assert a["success_rate"] == 1.0
    assert b["failed"] == 1 and b["success_rate"] == pytest.approx(1 / 3)  # failure counts
    md = (sweep / "results.md").read_text()
    assert "| a | 3 | 0 | 100 % | 12 ± 2 |" in md and "| b | 3 | 1 | 33 % | 21 ± 1.4 |" in md
    assert "| detector.type | b | 1/3 (33.3 %) |" in md  # the failed run counts as no success


def test_report_tau_errors_split_by_phase_and_motion(tmp_path: Path) -> None:
    _run(tmp_path / "runs" / "r", {}, n=40, bias=1.05)
    e = tau_errors(tau_pairs(tmp_path / "runs" / "r", "l"))
    assert e["sense"] == pytest.approx(0.05) and e["act"] == pytest.approx(1.0)
    # the frame after an act frame got its flow from the turn: "turning", though sensing
    assert e["straight"] == pytest.approx(0.05) and e["turning"] == pytest.approx(0.05)
    assert e["frames"] == 40
    manifest = {"runs": [{"name": "r", "variant": "v", "seed": 0, "params": {}}]}
    (tmp_path / "sweep.json").write_text(json.dumps(manifest))
    row = collect(tmp_path)[1][0]
    assert row["tau_err_l_act"] == pytest.approx(1.0) and row["tau_err_l"] == pytest.approx(0.05)


def test_report_tau_errors_sensed_turning_leaves_out_act_frames() -> None:
    pairs = {
        "per": [1.1, 3.0, 3.0, 1.2],
        "true": [1.0] * 4,
        "phase": ["sense", "act", "act", "sense"],
        "turning": [True, False, True, True],
    }
    e = tau_errors(pairs)
    assert e["sensed_turning"] == pytest.approx(0.15)  # frames 0 and 3
    assert e["turning"] == pytest.approx(0.2)  # frame 2's act flow counts there


def test_report_sweep_page_embeds_charts_and_tables(tmp_path: Path) -> None:
    sweep = _sweep_dir(tmp_path)
    assert main(["report", str(sweep)]) == 0
    page = (sweep / "report.html").read_text()
    assert "<td>12 ± 2</td>" in page and "test sweep" in page and "6 runs" in page
    images = _images(page)
    assert len(images) == 2  # metric bars, perceived against true tau
    assert all(img is not None and img.shape[0] > 200 and img.std() > 5 for img in images)
    assert (sweep / "metrics.png").is_file() and (sweep / "tau_compare.png").is_file()
    assert "<td>a</td><td>l</td><td>20</td><td>0.0 %</td>" in page  # tau error table


def test_report_sweep_page_of_many_cells_sums_them_by_world(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A bar per cell and a tau panel per cell are unreadable for hundreds of cells
    (the robustness suite's 552 drew a 23910 px wide chart and a 30 MB page)."""
    from tauframe.analysis import pages as report

    monkeypatch.setattr(report, "MAX_BARS", 1)
    monkeypatch.setattr(report, "MAX_TAU_PANELS", 1)
    sweep = _sweep_dir(tmp_path)
    assert main(["report", str(sweep)]) == 0
    page = (sweep / "report.html").read_text()
    assert "2 cells: success by world instead of a bar per cell" in page
    assert "the first 1 of 2 cells" in page
    images = _images(page)
    assert len(images) == 2 and not (sweep / "metrics.png").exists()
    chart = cv2.imread(str(sweep / "success_by_world.png"))
    assert chart is not None and chart.shape[1] < 2000 and chart.std() > 5


def test_report_run_page_from_a_real_run(tmp_path: Path) -> None:
    out = tmp_path / "run"
    demo = str(ROOT / "configs" / "demo.yaml")
    small = ["--set", "platform.frames=15", "--set", "platform.width=160"]
    assert (
        main(
            [
                "run",
                demo,
                *small,
                "--set",
                "platform.height=120",
                "--out",
                str(out),
                "--quiet",
                "--no-plots",
            ]
        )
        == 0
    )
    assert main(["report", str(out), "--out", str(tmp_path / "page.html")]) == 0
    page = (tmp_path / "page.html").read_text()
    summary = json.loads((out / "summary.json").read_text())
    assert f"<td>frames</td><td>{summary['frames']}</td>" in page
    assert "<td>platform.type</td><td>synthetic</td>" in page
    assert len(_images(page)) == 3  # trajectory, tau, commands (with phase/law timeline)
    assert {p.name for p in out.glob("*.png")} == {"trajectory.png", "tau.png", "commands.png"}


def test_report_bad_paths(tmp_path: Path) -> None:
    with pytest.raises(DataError, match=r"no sweep.json"):
        collect(tmp_path)
    assert main(["report", str(tmp_path / "nope")]) == 2
    assert main(["report", str(tmp_path)]) == 2  # neither a run nor a sweep
    (tmp_path / "sweep.json").write_text("{oops")
    with pytest.raises(DataError, match=r"sweep.json: not JSON"):
        collect(tmp_path)
