"""Sweeps (experiments.sweepfile, experiments.sweep, experiments.executors): the sweep
file, expansion into runs, validation before running, the local and Ray executors,
resuming, failures."""

from __future__ import annotations

import csv
import importlib.util
import json
import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import pytest
import yaml

from tauframe.cli import main
from tauframe.errors import ConfigError
from tauframe.experiments.executors import thread_limits, worker_init
from tauframe.experiments.sweepfile import expand, is_sweep_file, read_sweep
from tauframe.extend.manager import build_plugin_manager
from tauframe.extend.registry import Registry, build_registry

ROOT = Path(__file__).resolve().parents[2]
#: a small, fast synthetic run: 12 frames of 160x120
SMALL = {"platform.frames": 12, "platform.width": 160, "platform.height": 120}


def _sweep(tmp_path: Path, **body: Any) -> Path:
    data = {"base": str(ROOT / "configs" / "demo.yaml"), "set": SMALL, **body}
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _rows(out: Path) -> list[dict[str, str]]:
    with (out / "results.csv").open(newline="") as fh:
        return list(csv.DictReader(fh))


def test_sweep_file_errors_are_one_line_naming_the_key(tmp_path: Path) -> None:
    with pytest.raises(
        ConfigError, match=r"sweep.yaml:6: seedz: unknown key 'seedz'; did you mean 'seeds'"
    ):
        read_sweep(_sweep(tmp_path, seedz=2))
    with pytest.raises(
        ConfigError, match=r"zip: lists must have equal lengths \(got a.b: 2, c: 1\)"
    ):
        read_sweep(_sweep(tmp_path, zip={"a.b": [1, 2], "c": [3]}))
    with pytest.raises(ConfigError, match=r"grid.detector.type: list should have at least 1 item"):
        read_sweep(_sweep(tmp_path, grid={"detector.type": []}))
    with pytest.raises(ConfigError, match=r"base: no such config file"):
        expand(read_sweep(_sweep(tmp_path, base="nope.yaml")), tmp_path / "sweep.yaml", None)


def test_sweep_expands_variants_grid_zip_worlds_and_seeds(
    tmp_path: Path, registry: Registry
) -> None:
    path = _sweep(
        tmp_path,
        variants={"plain": {}, "noisy": {"platform.noise_std": 2.0}},
        grid={"detector.type": ["orb", "fast"]},
        zip={"flow.win_size": [15, 21], "flow.max_level": [2, 3]},
        worlds={"near": {"platform.distance_m": 8.0}, "far": {"platform.distance_m": 16.0}},
        seeds=[3, 5],
    )
    runs = expand(read_sweep(path), path, registry)
    assert len(runs) == 2 * 2 * 2 * 2 * 2
    assert len({r.name for r in runs}) == len(runs)
    run = next(r for r in runs if r.seed == 5 and r.world == "far" and "noisy" in r.variant)
    assert run.variant.startswith("noisy,detector.type=")
    config = yaml.safe_load(run.config_yaml)
    assert config["seed"] == 5 and config["platform"]["seed"] == 5  # both seed keys
    assert config["platform"]["distance_m"] == 16.0 and config["platform"]["noise_std"] == 2.0
    assert config["platform"]["frames"] == 12  # the common `set`
    pairs = {(r.params["flow.win_size"], r.params["flow.max_level"]) for r in runs}
    assert pairs == {(15, 2), (21, 3)}  # zipped, not a product


def test_sweep_exclude_drops_only_the_matching_combinations(
    tmp_path: Path, registry: Registry
) -> None:
    from tauframe.experiments.sweepfile import check_size

    path = _sweep(
        tmp_path,
        grid={"detector.type": ["orb", "fast"], "flow.win_size": [15, 21]},
        worlds={"near": {"platform.distance_m": 8.0}, "far": {"platform.distance_m": 16.0}},
        # a world without the axis: one value of it; a list matches any of its values
        exclude=[
            {"world": "far", "flow.win_size": 21},
            {"detector.type": ["fast"], "world": ["near"]},
        ],
        seeds=[3, 5],
    )
    spec = read_sweep(path)
    runs = expand(spec, path, registry)
    kept = {(r.world, r.params["detector.type"], r.params["flow.win_size"]) for r in runs}
    assert kept == {
        ("near", "orb", 15),
        ("near", "orb", 21),
        ("far", "orb", 15),
        ("far", "fast", 15),
    }
    assert len(runs) == 4 * 2 == check_size(spec, path)  # counted without expanding


def test_sweep_exclude_refuses_what_cannot_match(tmp_path: Path) -> None:
    grid = {"detector.type": ["orb", "fast"]}
    with pytest.raises(
        ConfigError,
        match=r"exclude: \[0\]: 'detector.typ' is not swept; did you mean 'detector.type'",
    ):
        read_sweep(_sweep(tmp_path, grid=grid, exclude=[{"detector.typ": "orb"}]))
    with pytest.raises(
        ConfigError, match=r"exclude: \[1\]: detector.type: 'orbb' is not one of its values"
    ):
        read_sweep(
            _sweep(
                tmp_path, grid=grid, exclude=[{"detector.type": "orb"}, {"detector.type": "orbb"}]
            )
        )
    with pytest.raises(ConfigError, match=r"exclude: \[0\]: 'world' is not swept"):
        read_sweep(_sweep(tmp_path, grid=grid, exclude=[{"world": "far"}]))


def test_sweep_validates_every_variant_before_running(tmp_path: Path) -> None:
    path = _sweep(tmp_path, grid={"detector.type": ["orb", "orbb"], "flow.win_sz": [9]})
    out = tmp_path / "out"
    with pytest.raises(ConfigError) as info:
        expand(read_sweep(path), path, build_registry(build_plugin_manager()))
    lines = info.value.problems
    assert any(
        "variant 'detector.type=orbb,flow.win_sz=9'" in p and "did you mean 'orb'" in p
        for p in lines
    )
    assert sum("unknown key 'win_sz'; did you mean 'win_size'" in p for p in lines) == 2
    assert main(["sweep", str(path), "--out", str(out)]) == 2
    assert not out.exists()  # nothing ran, nothing was written


def test_sweep_runs_records_failures_and_resumes(tmp_path: Path) -> None:
    # distance 0.2 m passes validation but the platform refuses it when it is built:
    # a failure at run time, recorded, while the other variant runs
    path = _sweep(tmp_path, variants={"ok": {}, "bad": {"platform.distance_m": 0.2}}, seeds=2)
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--workers", "2", "--quiet"]) == 1
    rows = {r["run"]: r for r in _rows(out)}
    assert sorted(rows) == ["bad/seed000", "bad/seed001", "ok/seed000", "ok/seed001"]
    assert {rows[n]["status"] for n in ("ok/seed000", "ok/seed001")} == {"ok"}
    assert rows["bad/seed000"]["status"] == "failed"
    assert "reach the plane" in rows["bad/seed000"]["error"]
    assert (out / "runs" / "bad" / "seed000" / "error.txt").is_file()
    assert int(rows["ok/seed001"]["frames"]) == 12 and float(rows["ok/seed001"]["seed"]) == 1
    md = (out / "results.md").read_text()
    assert "| ok | 2 | 0 | 100 % |" in md and "| bad | 2 | 2 | 0 % |" in md
    # a restart skips the finished runs (their files are untouched) and retries the failed
    done = out / "runs" / "ok" / "seed000" / "summary.json"
    stamp = done.stat().st_mtime_ns
    assert main(["sweep", str(path), "--out", str(out), "--quiet"]) == 1
    assert done.stat().st_mtime_ns == stamp
    # a changed config is not "finished": it runs again
    assert (
        main(["sweep", str(path), "--out", str(out), "--quiet", "--set", "platform.frames=8"]) == 1
    )
    assert done.stat().st_mtime_ns != stamp
    assert int(_rows(out)[0]["frames"]) == 8
    # a run that now fails before writing anything does not keep its old summary
    bad = ["--set", "platform.distance_m=0.2"]
    assert main(["sweep", str(path), "--out", str(out), "--quiet", *bad]) == 1
    assert {r["status"] for r in _rows(out)} == {"failed"} and not done.exists()


def test_sweep_workers_are_single_threaded_before_numpy_loads() -> None:
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(1, mp_context=ctx, initializer=worker_init) as pool:
        got = pool.submit(thread_limits).result()
    # OpenBLAS reads its thread count once, when numpy loads: the modules a worker
    # unpickles its task from must not load numpy before worker_init has run
    assert got["numpy_before_init"] is False
    assert got["OMP_NUM_THREADS"] == got["OPENBLAS_NUM_THREADS"] == "1" and got["cv2"] == 1


def test_sweep_shipped_sweep_files_validate_all_their_runs() -> None:
    from tauframe.plugins.controllers import scripted

    # the scripted controller by its entry-point name, so this works before and after
    # the entry point is installed (pluggy skips an entry point already registered)
    reg = build_registry(build_plugin_manager(plugins=[("tauframe-scripted", scripted)]))
    files = [p for p in sorted((ROOT / "configs").rglob("*.yaml")) if is_sweep_file(p)]
    assert {"detectors.yaml", "derotation.yaml", "sense_act_tau.yaml"} <= {p.name for p in files}
    for path in files:
        spec = read_sweep(path)
        if path.parent.name == "suites":  # thousands of runs: every cell, one seed each
            spec = spec.model_copy(update={"seeds": spec.seed_list[:1]})
        assert expand(spec, path, reg), path
    assert not is_sweep_file(ROOT / "configs" / "corridor.yaml")


@pytest.mark.slow
@pytest.mark.skipif(importlib.util.find_spec("ray") is None, reason="ray is not installed")
def test_sweep_ray_executor_on_a_local_instance(tmp_path: Path, monkeypatch: Any) -> None:
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    path = _sweep(tmp_path, grid={"detector.type": ["orb", "fast"]}, seeds=2)
    out = tmp_path / "out"
    assert (
        main(
            [
                "sweep",
                str(path),
                "--out",
                str(out),
                "--executor",
                "ray",
                "--workers",
                "2",
                "--quiet",
            ]
        )
        == 0
    )
    rows = _rows(out)
    assert [r["status"] for r in rows] == ["ok"] * 4
    for r in rows:  # the files came back from the Ray workers into ordinary run dirs
        run = out / "runs" / r["run"]
        assert json.loads((run / "summary.json").read_text())["frames"] == 12
        assert (run / "frames.csv").read_text().count("\n") == 13
