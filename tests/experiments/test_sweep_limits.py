"""Sweeps and the bench refuse what cannot be run (issue 14, item 10 and the bench's
``--size``) in a second and one line; Ctrl-C to a sweep (item 11) starts nothing
new, with the local and the Ray executor, and exits 130 at once."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import types
from pathlib import Path
from typing import Any

import pytest
from support.signals import default_sigint

from tauframe.cli import main
from tauframe.experiments.executors import RunSpec, run_ray
from tauframe.experiments.sweepfile import MAX_RUNS, count_runs, read_sweep

ROOT = Path(__file__).resolve().parents[2]
DEMO = str(ROOT / "configs" / "demo.yaml")
TAUFRAME = str(Path(sys.executable).with_name("tauframe"))


def sweep_file(tmp_path: Path, body: str) -> Path:
    path = tmp_path / "s.yaml"
    path.write_text(f"base: {DEMO}\n{body}")
    return path


def refused(argv: list[str], capsys: pytest.CaptureFixture[str], fragment: str) -> None:
    started = time.perf_counter()
    assert main(argv) == 2
    assert time.perf_counter() - started < 5  # counted, not expanded
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith("tauframe: error: ") and fragment in line, line


def test_huge_sweeps_are_counted_and_refused_at_once(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    seeds = sweep_file(tmp_path, "seeds: 100000000\n")
    refused(["sweep", str(seeds), "--dry-run"], capsys, "100000000 runs (100000000 seeds)")
    grid = "grid:\n" + "".join(f"  k{i}: [{', '.join(map(str, range(1000)))}]\n" for i in (1, 2))
    big = sweep_file(tmp_path, grid.replace("k1", "platform.speed").replace("k2", "platform.fps"))
    refused(
        ["sweep", str(big), "--dry-run"],
        capsys,
        f"1000000 runs (1000x1000 grid); at most {MAX_RUNS}",
    )


def test_the_limit_is_configurable(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = sweep_file(tmp_path, "variants: {a: {}, b: {}}\nseeds: 3\n")
    assert count_runs(read_sweep(path)) == {
        "worlds": 1, "variants": 2, "grid": 1, "zip": 1, "seeds": 3,
    }  # fmt: skip
    refused(
        ["sweep", str(path), "--dry-run", "--max-runs", "5"],
        capsys,
        "6 runs (2 variants x 3 seeds); at most 5",
    )
    assert main(["sweep", str(path), "--dry-run", "--max-runs", "6"]) == 0
    capsys.readouterr()
    path.write_text(path.read_text() + "max_runs: 4\n")
    refused(["sweep", str(path), "--dry-run"], capsys, "at most 4 (max_runs: in the sweep file")
    assert main(["sweep", str(path), "--dry-run", "--max-runs", "6"]) == 0  # the option wins
    capsys.readouterr()
    refused(
        ["sweep", str(path), "--dry-run", "--max-runs", "0"], capsys, "--max-runs: must be >= 1"
    )


# --- Ctrl-C -------------------------------------------------------------------------


def interrupted_sweep(tmp_path: Path, group: bool) -> tuple[int, float, dict[str, list[str]]]:
    """A 3-run sweep with one worker, SIGINT once the first run is under way (to the
    process group as a terminal's Ctrl-C does, or to the driver only)."""
    path = sweep_file(tmp_path, "set: {platform.frames: 3000, platform.speed: 0.001}\nseeds: 3\n")
    out = tmp_path / "out"
    argv = [TAUFRAME, "sweep", str(path), "--out", str(out), "--workers", "1", "--quiet"]
    proc = subprocess.Popen(
        argv, start_new_session=True, stderr=subprocess.PIPE, text=True, preexec_fn=default_sigint
    )
    deadline = time.monotonic() + 120
    while not list(out.glob("runs/*/*/frames.csv")):
        assert proc.poll() is None, proc.stderr.read() if proc.stderr else ""
        assert time.monotonic() < deadline
        time.sleep(0.05)
    time.sleep(1.0)
    sent = time.monotonic()
    if group:
        os.killpg(proc.pid, signal.SIGINT)
    else:
        os.kill(proc.pid, signal.SIGINT)
    code = proc.wait(120)
    took = time.monotonic() - sent
    runs = {d.name: sorted(p.name for p in d.iterdir()) for d in out.glob("runs/*/*")}
    return code, took, runs


@pytest.mark.slow
@pytest.mark.parametrize("group", [True, False], ids=["ctrl-c", "driver-only"])
def test_ctrl_c_cancels_the_queued_runs_at_once(tmp_path: Path, group: bool) -> None:
    code, took, runs = interrupted_sweep(tmp_path, group)
    assert code == 130
    assert took < 20, took  # a whole run of this sweep takes longer
    assert sorted(runs) == ["seed000"], runs  # seed001 and seed002 never started
    summary = json.loads(
        (tmp_path / "out" / "runs" / "base" / "seed000" / "summary.json").read_text()
    )
    assert summary["interrupted"] is True


def test_ray_ctrl_c_cancels_what_was_submitted(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The Ray executor on a fake ``ray``: a KeyboardInterrupt while waiting cancels
    every submitted task and submits nothing more."""
    submitted: list[str] = []
    cancelled: list[tuple[str, bool]] = []

    class Remote:
        def remote(self, spec: RunSpec) -> str:
            submitted.append(spec.name)
            return spec.name

    def wait(refs: list[str], num_returns: int) -> Any:
        raise KeyboardInterrupt

    fake = types.SimpleNamespace(
        init=lambda **kw: None,
        shutdown=lambda: None,
        remote=lambda **kw: lambda fn: Remote(),
        wait=wait,
        cancel=lambda ref, force=False: cancelled.append((ref, force)),
        exceptions=types.SimpleNamespace(RayError=RuntimeError),
    )
    monkeypatch.setitem(sys.modules, "ray", fake)
    todo = [RunSpec(f"r{i}", "v", None, i, {}, "x: 1\n") for i in range(5)]
    with pytest.raises(KeyboardInterrupt):
        run_ray(todo, tmp_path, 2, None, lambda spec, result: None)
    assert submitted == ["r0", "r1"]  # the queue beyond the workers never went out
    assert cancelled == [("r0", True), ("r1", True)]


# --- bench --------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["--size", "100000x100000"], "--size: at most 4096x4096"),
        (
            ["--size", "4096x4096", "--frames", "200"],
            "the sequence would take 3.1 GiB; at most 2 GiB",
        ),
        (["--features", "100001"], "--features: must be at most 100000"),
        (["--frames", "100001"], "--frames: must be at most 100000"),
        (["--threads", "5000"], "--threads and --repeat: at most"),
    ],
)
def test_bench_sizes_that_cannot_fit_are_refused_before_rendering(
    argv: list[str], fragment: str, capsys: pytest.CaptureFixture[str]
) -> None:
    refused(["bench", *argv], capsys, fragment)


def test_sweep_set_seeds_changes_the_sweep_file_not_the_runs(tmp_path: Path) -> None:
    """`--set seeds=3` is the quick form of a long sweep: it sets the sweep file's own
    key (a pipeline config has no `seeds`), while other keys still go to every run."""
    from tauframe.experiments.sweepfile import split_sets

    (tmp_path / "base.yaml").write_text("platform: {type: synthetic, frames: 3}\n")
    path = tmp_path / "sweep.yaml"
    path.write_text("base: base.yaml\nseeds: 20\n")
    own, runs = split_sets(["seeds=3", "platform.frames=2", "max_runs=5"])
    assert own == ["seeds=3", "max_runs=5"] and runs == ["platform.frames=2"]
    spec = read_sweep(path, own)
    assert spec.seed_list == [0, 1, 2] and spec.max_runs == 5
    assert (
        main(
            [
                "sweep",
                str(path),
                "--set",
                "seeds=3",
                "--dry-run",
                "--quiet",
                "--out",
                str(tmp_path / "out"),
            ]
        )
        == 0
    )
    assert (
        main(
            [
                "sweep",
                str(path),
                "--set",
                "seeds=0",
                "--dry-run",
                "--quiet",
                "--out",
                str(tmp_path / "out"),
            ]
        )
        == 2
    )
