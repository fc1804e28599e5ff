"""`tauframe bench`: its report, and that the framework and the bare loop compute the
same thing (same tracks, same ROI readings on every frame), which is what makes
their time ratio an overhead. Speeds are measured by the bench, not asserted here."""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any, ClassVar

import pytest
from pydantic import BaseModel
from tauframe.plugins.detectors import grid
from tauframe.plugins.tau.magnitude import MagnitudeConfig, MagnitudeTau

from tauframe.cli import build_parser, main
from tauframe.cli.bench import options
from tauframe.experiments.bench import BenchOptions, run_bench
from tauframe.extend.manager import build_plugin_manager
from tauframe.extend.registry import build_registry

SMALL = ["--size", "160x120", "--frames", "12", "--features", "80", "--repeat", "1"]


def bench_args(*extra: str) -> BenchOptions:
    return options(build_parser().parse_args(["bench", *SMALL, *extra]))


def test_bench_json_report(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", *SMALL, "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    for key in ("frame_size", "n_features", "ms_per_frame", "fps", "bare_ms_per_frame"):
        assert report[key] is not None, key
    assert report["frame_size"] == "160x120" and report["n_features"] == 80
    assert report["pipeline"]["detector"] == "orb" and report["pipeline"]["fb_max_px"] == 1.0
    assert report["agree"] is True
    assert report["steady"]["frames"] + report["redetect"]["frames"] == 12
    assert report["redetect"]["frames"] >= 1  # frame 0 detects
    # the ratio as reported, not a speed bound (a timing limit failed a CI run under
    # load, 2.5 against 2.0: speed targets live in the benchmark's output)
    ratio = report["ms_per_frame"] / report["bare_ms_per_frame"]
    assert report["overhead_ratio"] == pytest.approx(ratio, rel=0.01, abs=0.01)
    assert report["fps"] == pytest.approx(1e3 / report["ms_per_frame"], rel=1e-3)
    stages = report["stages"]
    assert stages["detect_calls"] == report["redetect"]["frames"]
    assert stages["flow_ms"] <= stages["tracker_ms"]


def test_bench_bare_loop_matches_budgets_shi_tomasi_and_farneback(tmp_path: Path) -> None:
    config = tmp_path / "bands.yaml"
    config.write_text(
        "detector: {type: shi_tomasi}\n"
        "flow: {type: farneback, fb_max_px: 0.5}\n"
        "rois: {type: paper5, statistic: median, min_count: 3}\n"
        "supervisor:\n"
        "  redetect:\n"
        "    min_ratio: 1.0\n"
        "    budgets: [{x0: 0, x1: 0.4167, n: 30}, {x0: 0.4167, x1: 0.5833, n: 20},"
        " {x0: 0.5833, x1: 1, n: 30}]\n"
    )
    reg = build_registry(build_plugin_manager())
    report = run_bench(bench_args("--config", str(config)), reg)
    assert report["pipeline"]["budgets"] is True and report["pipeline"]["flow"] == "farneback"
    assert report["redetect"]["frames"] >= 2
    assert report["agree"] is True


def test_bench_bare_loop_matches_the_grid_detector() -> None:
    reg = build_registry(build_plugin_manager(plugins=[("tauframe-grid-points", grid)]))
    args = bench_args("--set", "detector.type=grid", "--set", "flow.fb_max_px=null")
    report = run_bench(args, reg)
    assert report["pipeline"]["detector"] == "grid" and report["agree"] is True


class OtherTau(MagnitudeTau):
    name: ClassVar[str] = "other_tau"
    Config: ClassVar[type[BaseModel]] = MagnitudeConfig


class _Plugin:
    from tauframe.extend.hookspecs import hookimpl

    @staticmethod
    @hookimpl
    def register_tau(register: Any) -> None:
        register(OtherTau)


def test_bench_without_a_bare_equivalent_reports_why() -> None:
    reg = build_registry(build_plugin_manager(plugins=[("other-tau", _Plugin())]))
    report = run_bench(bench_args("--set", "tau.type=other_tau"), reg)
    assert report["bare_ms_per_frame"] is None and report["overhead_ratio"] is None
    assert report["bare_note"] == "tau 'other_tau' has no bare-loop equivalent"
    assert report["ms_per_frame"] > 0


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--size", "640by480"], r"--size: expected WIDTHxHEIGHT"),
        (["--frames", "1"], r"--frames: must be at least 2 \(got 1\)"),
        (["--set", "flow.win_size=1"], r"flow.win_size: .*greater than or equal to 3"),
    ],
)
def test_bench_bad_input_is_one_line_and_exit_2(
    argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["bench", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert re.search(message, err), err


def test_bench_text_report_and_tau_options(capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["bench", *SMALL, "--set", "tau.derotate=true", "--set", "tau.centre=image_centre"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert out.startswith("tauframe bench 160x120, 80 features, 12 frames, 1 thread(s)")
    assert "steady (LK only)" in out and "readings agree: True" in out
