"""Durable run directories: a real `tauframe run` process interrupted (SIGINT,
SIGTERM) stops the robot and writes a complete directory; killed (SIGKILL) it
leaves valid CSV holding every row older than the flush interval."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest
from support.signals import default_sigint

from tauframe.config.model import dump, validate
from tauframe.core.pipeline import FrameResult, Pipeline
from tauframe.extend.registry import Registry
from tauframe.io.runlog import RunLog

#: a platform that takes 0.1 s a frame (or stops producing frames at TF_STALL_AT, like a
#: dead camera) and logs, unbuffered, when it yields each frame and what it is told
SCRIPT = """
import os, sys, time
from tauframe import cli
from tauframe.extend import manager
from tauframe.extend.hookspecs import hookimpl
from tauframe.extend.manager import build_plugin_manager
from tauframe.plugins.platforms.synthetic import SyntheticPlatform
from tauframe.extend.registry import build_registry
from tauframe.core.types import Command

LOG = os.open(os.environ["TF_LOG"], os.O_WRONLY | os.O_CREAT | os.O_APPEND)
STALL_AT = int(os.environ.get("TF_STALL_AT", "-1"))

def note(text):
    os.write(LOG, f"{text} {time.time():.6f}\\n".encode())

class Slow(SyntheticPlatform):
    name = "slow"

    def __exit__(self, exc_type, exc, tb):
        self.apply(Command(0.0, 0.0, "stop"))  # what a robot platform does on the way out
        note(f"exit {exc_type.__name__ if exc_type else None}")

    def frames(self):
        for frame in super().frames():
            if frame.index == STALL_AT:
                time.sleep(600)
            time.sleep(0.1)
            note(f"frame {frame.index}")
            yield frame

    def apply(self, command):
        super().apply(command)
        note(f"apply {command.v} {command.u} {command.law}")

class Plugin:
    @hookimpl
    def register_platforms(self, register):
        register(Slow)

manager.load_registry = lambda: build_registry(build_plugin_manager(plugins=[("slow", Plugin())]))
sys.exit(cli.main(sys.argv[1:]))
"""


def start(tmp_path: Path, stall_at: int = -1) -> tuple[subprocess.Popen[bytes], Path, Path]:
    script = tmp_path / "slow_run.py"
    script.write_text(SCRIPT)
    cfg = tmp_path / "slow.yaml"
    cfg.write_text("platform: {type: slow, frames: 300, width: 160, height: 120}\n")
    out, log = tmp_path / "run", tmp_path / "platform.log"
    proc = subprocess.Popen(
        [sys.executable, str(script), "run", str(cfg), "--out", str(out), "--quiet", "--no-plots"],
        env={**os.environ, "TF_LOG": str(log), "TF_STALL_AT": str(stall_at)},
        stderr=subprocess.PIPE,
        preexec_fn=default_sigint,
    )
    deadline = time.monotonic() + 60
    while not (out / "frames.csv").is_file() or (out / "frames.csv").stat().st_size == 0:
        if proc.poll() is not None or time.monotonic() > deadline:
            proc.kill()
            pytest.fail("the run did not start writing frames.csv")
        time.sleep(0.02)
    return proc, out, log


def signal_after(proc: subprocess.Popen[bytes], sig: int, after_s: float) -> tuple[int, float]:
    """Send ``sig`` after ``after_s``; the exit status and the wall time it was sent."""
    try:
        time.sleep(after_s)
        assert proc.poll() is None, "the run ended before the signal"
        sent = time.time()
        proc.send_signal(sig)
        return proc.wait(timeout=30), sent
    finally:
        proc.kill()
        proc.wait()


def events(log: Path) -> list[tuple[str, float]]:
    out = []
    for line in log.read_text().splitlines():
        what, stamp = line.rsplit(" ", 1)
        out.append((what, float(stamp)))
    return out


def read_rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_durable_interrupt_stops_the_robot_and_completes_the_run_dir(
    sig: int, tmp_path: Path
) -> None:
    proc, out, log = start(tmp_path)
    status, _ = signal_after(proc, sig, after_s=0.8)
    assert status == 130
    assert proc.stderr is not None and b"Traceback" not in proc.stderr.read()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["interrupted"] is True and summary["error"] is None
    rows = read_rows(out / "frames.csv")
    assert len(rows) == summary["frames"] >= 3  # the buffered rows were flushed too
    assert [r["frame"] for r in rows] == [str(i) for i in range(len(rows))]
    assert sorted(p.name for p in out.iterdir()) == ["config.yaml", "frames.csv", "summary.json"]
    seen = [what for what, _ in events(log)]
    assert seen[-2:] == ["apply 0.0 0.0 stop", "exit KeyboardInterrupt"]  # stopped last
    assert sum(w.startswith("apply") for w in seen) == summary["frames"] + 1


@pytest.mark.slow
def test_durable_sigkill_keeps_every_row_older_than_a_second(tmp_path: Path) -> None:
    proc, out, log = start(tmp_path)
    status, killed = signal_after(proc, signal.SIGKILL, after_s=2.7)
    assert status == -signal.SIGKILL
    assert not (out / "summary.json").exists()  # it really died mid-run
    text = (out / "frames.csv").read_text()
    assert text.endswith("\n")  # no half-written line
    rows = read_rows(out / "frames.csv")
    header = text.splitlines()[0].split(",")
    assert all(None not in r and len(r) == len(header) for r in rows)
    assert [r["frame"] for r in rows] == [str(i) for i in range(len(rows))]
    yielded = {int(w.split()[1]): t for w, t in events(log) if w.startswith("frame")}
    # every frame produced more than the flush interval (1 s, plus scheduling slack)
    # before the kill has its row on disk
    old = [k for k, t in yielded.items() if t <= killed - 1.15]
    assert len(old) >= 10
    assert len(rows) >= max(old) + 1


@pytest.mark.slow
def test_durable_sigkill_during_a_stall_keeps_the_rows_before_it(tmp_path: Path) -> None:
    """No frame comes to push the buffered rows out: the flusher writes them."""
    proc, out, log = start(tmp_path, stall_at=6)
    deadline = time.monotonic() + 30
    while not any(w == "frame 5" for w, _ in events(log)) and time.monotonic() < deadline:
        time.sleep(0.02)
    status, _ = signal_after(proc, signal.SIGKILL, after_s=1.6)
    assert status == -signal.SIGKILL
    assert [r["frame"] for r in read_rows(out / "frames.csv")] == [str(i) for i in range(6)]


@pytest.fixture(scope="module")
def results(registry: Registry) -> tuple[Any, list[FrameResult]]:
    platform = {"type": "synthetic", "frames": 6, "width": 160, "height": 120, "fps": 30}
    config = validate(
        {"platform": platform, "rois": {"type": "paper5", "min_count": 3}}, registry, "x"
    )
    got: list[FrameResult] = []
    Pipeline(config, registry).run(got.append)
    return config, got


def test_durable_buffered_rows_reach_the_file_without_another_frame(
    tmp_path: Path, results: tuple[Any, list[FrameResult]]
) -> None:
    config, frames = results
    log = RunLog(tmp_path, dump(config), config.rois, flush_s=0.2)
    path = tmp_path / "frames.csv"
    for r in frames:
        log(r)
    assert len(path.read_text().splitlines()) == 2  # the first row at once, the rest buffered
    time.sleep(0.3)
    assert len(path.read_text().splitlines()) == 7  # flushed by the thread, no frame came
    log.close({}, {}, 0)
    assert len(read_rows(path)) == 6


def test_durable_files_are_written_whole(
    tmp_path: Path, results: tuple[Any, list[FrameResult]]
) -> None:
    config, frames = results
    log = RunLog(tmp_path, dump(config), config.rois)
    for r in frames:
        log(r)
    log.close({"type": "synthetic"}, {}, 0, interrupted=True)
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "config.yaml",
        "frames.csv",
        "summary.json",
    ]  # no temporary file left behind
    assert json.loads((tmp_path / "summary.json").read_text())["interrupted"] is True
    assert (tmp_path / "config.yaml").read_text() == dump(config)
    log.close({"type": "synthetic"}, {}, 0)  # closing twice is harmless
