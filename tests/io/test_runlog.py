"""The run directory: frames.csv columns and flushing, summary.json, a killed run."""

from __future__ import annotations

import csv
import dataclasses
import json
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest

from tauframe import __version__
from tauframe.config.model import dump, validate
from tauframe.core.pipeline import FrameResult, Pipeline
from tauframe.extend.registry import Registry
from tauframe.io import runlog as runlog_module
from tauframe.io.runlog import RunLog

PLATFORM = {"type": "synthetic", "frames": 6, "width": 160, "height": 120, "fps": 30}
SMALL: dict[str, Any] = {
    "version": 1,
    "platform": PLATFORM,
    "rois": {"type": "paper5", "min_count": 3},
    "supervisor": {"redetect": {"max_features": 150, "min_tracks": 40}},
}


@pytest.fixture(scope="module")
def results(registry: Registry) -> tuple[Any, list[FrameResult]]:
    config = validate(SMALL, registry, "small")
    got: list[FrameResult] = []
    Pipeline(config, registry).run(got.append)
    return config, got


def read_csv(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


def write_run(tmp_path: Path, config: Any, results: list[FrameResult], **close: Any) -> Path:
    log = RunLog(tmp_path, dump(config), config.rois)
    for r in results:
        log(r)
    log.close({"type": "synthetic"}, close.pop("metrics", {}), config.seed, **close)
    return tmp_path


def test_runlog_frames_csv_has_a_row_per_frame_and_the_columns(
    tmp_path: Path, results: tuple[Any, list[FrameResult]]
) -> None:
    config, frames = results
    rows = read_csv(write_run(tmp_path, config, frames) / "frames.csv")
    assert len(rows) == len(frames) == 6
    names = [roi.name for roi in frames[0].regions]
    required = ["frame", "t", "n_tracks", "redetected", "phase", "law", "v", "u", "x", "y", "yaw"]
    for column in required + [f"tau_{n}" for n in names] + [f"tau_true_{n}" for n in names]:
        assert column in rows[0], column
    assert [float(r["t"]) for r in rows] == pytest.approx([i / 30 for i in range(6)], abs=1e-6)
    assert rows[0]["redetected"] == "1"
    # frame 0 has no flow yet: every ROI is empty, not zero
    assert all(rows[0][f"tau_{n}"] == "" for n in names)
    assert rows[3]["tau_fl"] != ""


def test_runlog_counts_ego_motion_outliers_apart_from_the_other_drops(
    tmp_path: Path, results: tuple[Any, list[FrameResult]]
) -> None:
    """n_rejected (reject_deg's ego-motion outliers) is its own column; n_dropped keeps
    counting every dropped feature, the rejected ones included."""
    from dataclasses import replace

    config, frames = results
    marked = [replace(r, tau=replace(r.tau, n_dropped=9, n_rejected=4)) for r in frames]
    rows = read_csv(write_run(tmp_path, config, marked) / "frames.csv")
    assert all(r["n_rejected"] == "4" and r["n_dropped"] == "9" for r in rows)
    plain_rows = read_csv(write_run(tmp_path / "plain", config, frames) / "frames.csv")
    assert all(r["n_rejected"] == "0" for r in plain_rows)  # reject_deg off: none


def test_runlog_true_tau_is_the_plane_distance_over_speed(
    tmp_path: Path, results: tuple[Any, list[FrameResult]]
) -> None:
    config, frames = results
    rows = read_csv(write_run(tmp_path, config, frames) / "frames.csv")
    for row in rows[1:]:
        t = float(row["t"])
        expected = 12.0 - 1.0 * t  # plane 12 m ahead at t = 0, approached at 1 m/s
        for name in ("fl", "l", "r", "fr"):
            assert float(row[f"tau_true_{name}"]) == pytest.approx(expected, rel=1e-3)
        assert float(row["x"]) == pytest.approx(t, abs=1e-6)


def test_runlog_summary_holds_counts_versions_facts_and_metrics(
    tmp_path: Path, results: tuple[Any, list[FrameResult]]
) -> None:
    config, frames = results
    out = write_run(tmp_path, config, frames, metrics={"collisions": 0, "frames": 99})
    summary = json.loads((out / "summary.json").read_text())
    assert summary["frames"] == 6
    assert summary["platform_frames"] == 99  # a platform metric never hides a core key
    assert summary["collisions"] == 0
    assert sum(summary["law_counts"].values()) == 6
    assert summary["perception_ms_median"] > 0
    assert summary["wall_time_s"] > 0
    assert summary["versions"]["tauframe"] == __version__
    assert {"opencv", "numpy"} <= set(summary["versions"])
    assert summary["seed"] == config.seed
    assert summary["platform"] == {"type": "synthetic"}
    assert summary["interrupted"] is False and summary["error"] is None
    assert 0 <= summary["tau_rel_error_median"] < 0.2


def test_runlog_column_appearing_later_widens_the_header(
    tmp_path: Path, results: tuple[Any, list[FrameResult]]
) -> None:
    config, frames = results
    blind = [dataclasses.replace(r, frame=dataclasses.replace(r.frame, truth=None)) for r in frames]
    rows = read_csv(write_run(tmp_path, config, blind[:3] + frames[3:]) / "frames.csv")
    assert len(rows) == 6
    assert [r["x"] for r in rows[:3]] == ["", "", ""]
    assert float(rows[4]["x"]) == pytest.approx(4 / 30, abs=1e-6)
    assert rows[4]["tau_true_l"] != ""


def test_runlog_rows_reach_the_file_at_each_flush(
    tmp_path: Path, results: tuple[Any, list[FrameResult]], monkeypatch: pytest.MonkeyPatch
) -> None:
    config, frames = results
    clock = [100.0]
    monkeypatch.setattr(runlog_module.time, "monotonic", lambda: clock[0])
    log = RunLog(tmp_path, dump(config), config.rois, flush_s=1.0)
    path = tmp_path / "frames.csv"
    log(frames[0])
    assert len(path.read_text().splitlines()) == 2  # header and the first row at once
    clock[0] += 0.5
    log(frames[1])
    assert len(path.read_text().splitlines()) == 2  # within the second: buffered
    clock[0] += 0.6
    log(frames[2])
    assert len(path.read_text().splitlines()) == 4  # a second passed: on disk
    log.close({}, {}, 0)
    assert len(path.read_text().splitlines()) == 4


SLOW_RUN = """
import sys, time
from tauframe import cli
from tauframe.extend import manager
from tauframe.extend.hookspecs import hookimpl
from tauframe.extend.manager import build_plugin_manager
from tauframe.plugins.platforms.synthetic import SyntheticPlatform
from tauframe.extend.registry import build_registry

class Slow(SyntheticPlatform):
    name = "slow"

    def frames(self):
        for frame in super().frames():
            time.sleep(0.1)
            yield frame

class Plugin:
    @hookimpl
    def register_platforms(self, register):
        register(Slow)

manager.load_registry = lambda: build_registry(build_plugin_manager(plugins=[("slow", Plugin())]))
sys.exit(cli.main(sys.argv[1:]))
"""


def start_slow_run(tmp_path: Path) -> tuple[subprocess.Popen[bytes], Path]:
    """A `tauframe run` of a platform that takes 0.1 s a frame, once its CSV has rows."""
    script = tmp_path / "slow_run.py"
    script.write_text(SLOW_RUN)
    cfg = tmp_path / "slow.yaml"
    cfg.write_text("platform: {type: slow, frames: 300, width: 160, height: 120}\n")
    out = tmp_path / "run"
    proc = subprocess.Popen(
        [sys.executable, str(script), "run", str(cfg), "--out", str(out), "--quiet"]
    )
    deadline = time.monotonic() + 60
    while not (out / "frames.csv").is_file() or (out / "frames.csv").stat().st_size == 0:
        if proc.poll() is not None or time.monotonic() > deadline:
            proc.kill()
            pytest.fail("the slow run did not start writing frames.csv")
        time.sleep(0.05)
    return proc, out


def stop(proc: subprocess.Popen[bytes], sig: int, after_s: float) -> int:
    try:
        time.sleep(after_s)
        assert proc.poll() is None, "the run ended before it was stopped"
        proc.send_signal(sig)
        return proc.wait(timeout=30)
    finally:
        proc.kill()
        proc.wait()


@pytest.mark.slow
def test_runlog_killed_run_keeps_parseable_rows(tmp_path: Path) -> None:
    proc, out = start_slow_run(tmp_path)
    assert stop(proc, signal.SIGKILL, after_s=2.5) == -signal.SIGKILL
    assert not (out / "summary.json").exists()  # it really died mid-run
    text = (out / "frames.csv").read_text()
    assert text.endswith("\n")  # no half-written line
    rows = read_csv(out / "frames.csv")
    assert len(rows) >= 10  # ~0.1 s a frame for 2.5 s, at most a second of it unflushed
    header = text.splitlines()[0].split(",")
    assert [r["frame"] for r in rows] == [str(i) for i in range(len(rows))]
    assert all(None not in r and len(r) == len(header) for r in rows)


@pytest.mark.slow
def test_runlog_terminated_run_writes_summary_and_every_row(tmp_path: Path) -> None:
    proc, out = start_slow_run(tmp_path)
    assert stop(proc, signal.SIGTERM, after_s=0.5) == 130
    summary = json.loads((out / "summary.json").read_text())
    assert summary["interrupted"] is True
    rows = read_csv(out / "frames.csv")
    assert len(rows) == summary["frames"] >= 3  # the buffered rows were flushed too


def _blind(r: FrameResult) -> FrameResult:
    """The frame with no ROI reading (too few features each) and absurd taus: what a
    featureless wall's few stray features give."""
    from tauframe.core.types import RoiReading

    readings = {n: RoiReading(n, None, 1) for n in r.readings}
    tau = dataclasses.replace(r.tau, tau=r.tau.tau * 20)
    return dataclasses.replace(r, readings=readings, tau=tau)


def _tau_error(tmp_path: Path, config: Any, frames: list[FrameResult]) -> Any:
    write_run(tmp_path, config, frames)
    return json.loads((tmp_path / "summary.json").read_text())["tau_rel_error_median"]


def test_runlog_tau_error_counts_only_features_a_reading_was_made_of(
    tmp_path: Path, results: tuple[Any, list[FrameResult]]
) -> None:
    """Issue 14: a featureless texture (p = 0) reported 1940 % from frames that read
    no tau at all; a frame with no reading now adds nothing."""
    config, frames = results
    good = _tau_error(tmp_path / "a", config, frames)
    assert good is not None and good < 0.2
    assert _tau_error(tmp_path / "b", config, [_blind(r) for r in frames]) is None
    mixed = [_blind(r) if i % 4 else r for i, r in enumerate(frames)]  # frames 0 and 4 read
    got = _tau_error(tmp_path / "c", config, mixed)
    assert got is not None and got < 0.2


def test_runlog_frames_csv_lines_end_in_a_plain_newline(
    tmp_path: Path, results: tuple[Any, list[FrameResult]]
) -> None:
    config, frames = results
    data = (write_run(tmp_path, config, frames) / "frames.csv").read_bytes()
    assert b"\r" not in data and data.count(b"\n") == len(frames) + 1
