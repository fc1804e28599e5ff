"""A worker that dies mid-run (a pybullet segfault under load took down a 624-run
sweep at run 185, and the other 439 were never run) costs only its own run."""

from __future__ import annotations

import multiprocessing
from pathlib import Path
from typing import Any

import pytest
from support import crashy

from tauframe.experiments.executors import RunSpec
from tauframe.experiments.local import RETRIES, run_local


def specs(modes: list[str | None]) -> list[RunSpec]:
    return [
        RunSpec(f"r{i:02d}", "v", None, i, {"crash": mode} if mode else {}, "")
        for i, mode in enumerate(modes)
    ]


def sweep(tmp_path: Path, todo: list[RunSpec], workers: int) -> dict[str, dict[str, Any]]:
    results: dict[str, dict[str, Any]] = {}

    def done(spec: RunSpec, result: dict[str, Any]) -> None:
        assert spec.name not in results, f"{spec.name} reported twice"
        results[spec.name] = result

    run_local(todo, tmp_path, workers, done, target=crashy.run)
    # every worker, the dead ones' replacements too, is gone: one left alive and waiting
    # would hang the interpreter at exit (it joins its children)
    assert multiprocessing.active_children() == []
    return results


@pytest.mark.slow
def test_run_local_a_crashing_run_fails_alone_and_the_rest_run(tmp_path: Path) -> None:
    todo = specs([None, None, None, "always", None, None, None, None])
    results = sweep(tmp_path, todo, workers=2)
    assert sorted(results) == [s.name for s in todo]
    failed = {name for name, r in results.items() if r["status"] != "ok"}
    assert failed == {"r03"}
    assert results["r03"]["error"] == (
        f"worker process died {RETRIES + 1} times (a crash or the memory limit)"
    )
    for spec in todo:
        if spec.name != "r03":
            assert (tmp_path / "runs" / spec.name / "summary.json").exists()


@pytest.mark.slow
def test_run_local_a_crash_under_load_is_tried_again(tmp_path: Path) -> None:
    todo = specs([None, "once", None, None, "once", None])
    results = sweep(tmp_path, todo, workers=2)
    assert {name: r["status"] for name, r in results.items()} == {s.name: "ok" for s in todo}
    # each crashed run was tried again in another, live process (counting distinct pids
    # was timing-dependent: under load one worker of a pool can serve every run it gets)
    for name in ("r01", "r04"):
        died = int((tmp_path / "runs" / name / "crashed-once").read_text())
        assert results[name]["pid"] != died


def test_run_local_a_run_that_raises_fails_and_its_worker_lives_on(tmp_path: Path) -> None:
    todo = specs([None, "raise", None])
    results = sweep(tmp_path, todo, workers=1)
    assert {name: r["status"] for name, r in results.items()} == {
        "r00": "ok", "r01": "failed", "r02": "ok",
    }  # fmt: skip
    assert results["r01"]["error"] == "ValueError: r01 raised"
    assert results["r00"]["pid"] == results["r02"]["pid"]  # one worker served all three


@pytest.mark.slow
def test_run_local_a_dead_worker_names_its_own_run_among_busy_ones(tmp_path: Path) -> None:
    """Two workers busy, one dies: only its run is tried again (the process pool this
    replaced broke as a whole and sent every run it held again)."""
    todo = [
        RunSpec(f"r{i:02d}", "v", None, i, {"crash": "once"} if i == 0 else {"sleep": 0.5}, "")
        for i in range(4)
    ]
    results = sweep(tmp_path, todo, workers=2)
    assert {name: r["status"] for name, r in results.items()} == {s.name: "ok" for s in todo}
    started = {
        s.name: len((tmp_path / "runs" / s.name / "tries").read_text().split()) for s in todo
    }
    assert started == {"r00": 2, "r01": 1, "r02": 1, "r03": 1}
