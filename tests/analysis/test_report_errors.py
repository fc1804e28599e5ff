"""Reports say what went wrong (issue 14): Ctrl-C while ``tauframe run`` plots is
recorded in summary.json, a failed sweep run's error is on the page, ``--roi`` names
a ROI the runs have."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from tauframe.analysis import plots
from tauframe.cli import main

ROOT = Path(__file__).resolve().parents[2]
SMALL = ["platform.frames=6", "platform.width=160", "platform.height=120"]


def run(tmp_path: Path, *extra: str) -> int:
    sets = [a for s in SMALL for a in ("--set", s)]
    args = ["run", str(ROOT / "configs" / "demo.yaml"), "--out", str(tmp_path), "--quiet"]
    return main([*args, *sets, *extra])


def test_ctrl_c_while_plotting_is_recorded(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def interrupted(*args: Any) -> Path:
        raise KeyboardInterrupt

    monkeypatch.setattr(plots, "_commands", interrupted)  # after tau.png, before commands.png
    assert run(tmp_path / "r") == 130
    summary = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert summary["plots_interrupted"] is True and summary["interrupted"] is False
    assert summary["frames"] == 6
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith("tauframe: interrupted while plotting; the run is complete")
    assert (tmp_path / "r" / "tau.png").is_file() and not (tmp_path / "r" / "commands.png").exists()
    assert not list((tmp_path / "r").glob(".*.tmp"))


def sweep_dir(tmp_path: Path) -> Path:
    """A sweep of two runs by hand: one finished, one that failed mid-run."""
    assert run(tmp_path / "sweep" / "runs" / "ok" / "seed000", "--no-plots") == 0
    bad = tmp_path / "sweep" / "runs" / "bad" / "seed000"
    bad.mkdir(parents=True)
    (bad / "error.txt").write_text("Traceback ...\nDataError: x.png: frame 3: cannot read\n")
    runs = [
        {"name": "ok/seed000", "variant": "ok", "seed": 0},
        {"name": "bad/seed000", "variant": "bad", "seed": 0},
    ]
    manifest = {"sweep": "s", "description": "", "runs": runs}
    (tmp_path / "sweep" / "sweep.json").write_text(json.dumps(manifest))
    return tmp_path / "sweep"


def test_sweep_page_shows_each_failed_runs_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder = sweep_dir(tmp_path)
    assert main(["report", str(folder)]) == 0
    page = (folder / "report.html").read_text()
    before_folded = page.split("<details>")[0]
    assert "1 failed runs" in before_folded
    assert "bad/seed000</td><td>DataError: x.png: frame 3: cannot read" in before_folded

    assert main(["report", str(folder), "--roi", "zz"]) == 2
    err = capsys.readouterr().err
    assert err.splitlines()[-1].startswith("tauframe: error: --roi zz: not a ROI of this sweep")
    assert main(["report", str(folder), "--roi", "fl"]) == 0
    assert main(["report", str(folder / "runs" / "ok" / "seed000"), "--roi", "fl"]) == 2
