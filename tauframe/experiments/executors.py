"""Executing a sweep's runs: one run in a worker, and on a Ray cluster (the local
executor, its worker processes on this machine, is :mod:`tauframe.experiments.local`).

A run is an ordinary run directory, written by the same :func:`tauframe.session.run_session`
as ``tauframe run``.
Workers are spawn-started and single-threaded (OpenCV, OpenMP, BLAS), so N workers on
N cores do not fight over them; the limits must be set before numpy and OpenCV load,
which is why this module and :mod:`tauframe.experiments.sweep` import nothing heavy at import
time. A run's failure is returned as its status, never raised, so one bad run does
not stop the others; a SIGINT interrupts the runs in progress, which record it.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from tauframe.errors import UserError

#: set in every worker before numpy, OpenCV or a BLAS is loaded
SINGLE_THREAD = {
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "NUMEXPR_NUM_THREADS": "1",
    "LP_NUM_THREADS": "1",  # Mesa llvmpipe (EGL without a GPU) renders on every core
}


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: where it goes, what it is, and its resolved config."""

    name: str  # directory under <sweep>/runs
    variant: str
    world: str | None
    seed: int
    params: dict[str, Any]
    config_yaml: str = field(repr=False)
    source: str = ""


# --- one run, in a worker -------------------------------------------------------------


def finished(run_dir: Path, config_yaml: str) -> bool:
    """A run is done when it holds this exact config and a summary without error."""
    try:
        summary = json.loads((run_dir / "summary.json").read_text())
        same = (run_dir / "config.yaml").read_text() == config_yaml
    except (OSError, ValueError):
        return False
    return bool(same and summary.get("error") is None and not summary.get("interrupted"))


#: what a run writes; an earlier attempt's copies go first, or a run that fails
#: before writing its own would look finished (or failed) with the old ones
RUN_FILES = ("config.yaml", "frames.csv", "summary.json", "error.txt")


def clear(run_dir: Path) -> None:
    run_dir.mkdir(parents=True, exist_ok=True)
    for name in RUN_FILES:
        (run_dir / name).unlink(missing_ok=True)


_ACTIVE = False  # a run is in progress in this worker: SIGINT interrupts it
_INTERRUPTED = False  # ...once: a second SIGINT (the terminal's and the driver's) must
# not break into the run's own cleanup (frames.csv, summary.json)
_CANCEL: Any = None  # the sweep's cancel event (set on Ctrl-C by the driver or a worker)
_SIGINT_SEEN = False  # this worker got a SIGINT: the sweep is being interrupted


def _on_sigint(signum: int, frame: Any) -> None:
    # only flags here: the cancel event takes a lock, which a handler must not
    global _INTERRUPTED, _SIGINT_SEEN
    _SIGINT_SEEN = True
    if _ACTIVE and not _INTERRUPTED:
        _INTERRUPTED = True
        raise KeyboardInterrupt


def _cancelled() -> bool:
    """Whether the sweep was interrupted (here or anywhere): then no run starts, and
    every other worker is told through the shared event."""
    if _CANCEL is None:
        return _SIGINT_SEEN
    if _SIGINT_SEEN:
        _CANCEL.set()
    return bool(_CANCEL.is_set())


_NUMPY_BEFORE_INIT: bool | None = None  # None: worker_init has not run here


def worker_init(cancel: Any = None) -> None:
    """Single-threaded numerics, set before numpy and OpenCV are imported, and a
    SIGINT that interrupts a run (which then records it) but not an idle worker.
    ``cancel`` is an event the driver sets on Ctrl-C: a run that a worker picks up
    after it returns at once without starting."""
    import signal
    import sys

    global _NUMPY_BEFORE_INIT, _CANCEL
    _CANCEL = cancel
    _NUMPY_BEFORE_INIT = "numpy" in sys.modules  # then BLAS may have its threads already
    os.environ.update(SINGLE_THREAD)
    import cv2

    cv2.setNumThreads(1)
    signal.signal(signal.SIGINT, _on_sigint)


def thread_limits() -> dict[str, Any]:
    """What a worker runs with: the environment limits, OpenCV's thread count, and
    whether numpy was loaded before worker_init could set them (it must not be)."""
    import cv2

    limits: dict[str, Any] = {k: os.environ.get(k) for k in SINGLE_THREAD}
    return {**limits, "cv2": cv2.getNumThreads(), "numpy_before_init": _NUMPY_BEFORE_INIT}


@dataclass
class _Cache:
    registry: Any = None


_CACHE = _Cache()


def execute(spec: RunSpec, run_dir: str) -> dict[str, Any]:
    """Run one config into ``run_dir``; a failure is returned, never raised."""
    import traceback

    global _ACTIVE, _INTERRUPTED
    if _cancelled():  # Ctrl-C came before this run started: it never does
        return {"status": "cancelled", "error": None, "wall_s": 0.0}
    out = Path(run_dir)
    clear(out)
    _INTERRUPTED = False
    start = time.perf_counter()
    _ACTIVE = True
    try:
        summary = _run(spec, out)
        status = "interrupted" if summary.get("interrupted") else "ok"
        if summary.get("error"):
            status = "failed"
        result = {"status": status, "error": summary.get("error")}
    except KeyboardInterrupt:
        result = {"status": "interrupted", "error": None}
    except Exception as exc:
        problems = getattr(exc, "problems", None)
        text = "; ".join(problems) if problems else str(exc)
        result = {"status": "failed", "error": f"{type(exc).__name__}: {text}"}
        (out / "error.txt").write_text(traceback.format_exc())
    finally:
        _ACTIVE = False
    _cancelled()  # an interrupted run: the queued ones, in any worker, do not start
    result["wall_s"] = round(time.perf_counter() - start, 3)
    return result


def _run(spec: RunSpec, out: Path) -> dict[str, Any]:
    from tauframe.config.model import validate
    from tauframe.core.pipeline import Pipeline
    from tauframe.extend import manager
    from tauframe.session import run_session

    if _CACHE.registry is None:
        _CACHE.registry = manager.load_registry()
    registry = _CACHE.registry
    config = validate(yaml.safe_load(spec.config_yaml), registry, spec.source)
    pipeline = Pipeline(config, registry, spec.source)
    return run_session(pipeline, out, spec.config_yaml, keep_errors=True)


def ray_task(spec: RunSpec) -> tuple[dict[str, Any], dict[str, bytes]]:
    """A run on a Ray worker, in its own temporary folder; the files travel back with
    the result, so a cluster needs no file system shared with the driver."""
    import shutil
    import tempfile

    import cv2

    cv2.setNumThreads(1)
    tmp = Path(tempfile.mkdtemp(prefix="tauframe-ray-"))
    try:
        result = execute(spec, str(tmp))
        files = {p.name: p.read_bytes() for p in tmp.iterdir() if p.is_file()}
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return result, files


# --- executors ----------------------------------------------------------------------

Done = Callable[[RunSpec, dict[str, Any]], None]


def run_ray(
    todo: list[RunSpec], out: Path, workers: int | None, address: str | None, done: Done
) -> None:
    try:
        import ray
    except ImportError:
        raise UserError(
            "--executor ray: ray is not installed (pip install 'tauframe[ray]')"
        ) from None
    address = address or os.environ.get("RAY_ADDRESS") or None
    options: dict[str, Any] = {"runtime_env": {"env_vars": SINGLE_THREAD}, "log_to_driver": False}
    if address is None:  # a local instance, sized like the local executor
        options.update(num_cpus=workers or os.cpu_count() or 1, include_dashboard=False)
    ray.init(address=address, **options)
    try:
        task = ray.remote(num_cpus=1)(ray_task)
        queue, pending = list(todo), dict[Any, RunSpec]()
        limit = workers if workers else len(todo)
        try:
            while queue or pending:
                while queue and len(pending) < limit:
                    spec = queue.pop(0)
                    pending[task.remote(spec)] = spec
                ready, _ = ray.wait(list(pending), num_returns=1)
                for ref in ready:
                    spec = pending.pop(ref)
                    try:
                        result, files = ray.get(ref)
                    except ray.exceptions.RayError as exc:
                        result, files = {"status": "failed", "error": f"ray: {exc}"}, {}
                    folder = out / "runs" / spec.name
                    clear(folder)
                    for name, data in files.items():
                        (folder / name).write_bytes(data)
                    done(spec, result)
        except KeyboardInterrupt:
            # Ctrl-C: the queue never starts, and what was submitted is cancelled now
            # (a cluster would otherwise run it to the end after the driver is gone)
            for ref in pending:
                ray.cancel(ref, force=True)
            raise
    finally:
        ray.shutdown()
