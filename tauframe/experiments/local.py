"""The local executor: a sweep's runs on N spawn-started worker processes of this machine.

Each worker is a process of its own with a pipe to the driver, and the driver waits on
the pipes and on the processes' sentinels together. That is why this is not
:class:`concurrent.futures.ProcessPoolExecutor`, which it replaced:

- a worker that dies (a pybullet segfault, the memory killer) names its run exactly
  (its sentinel fires while it holds one), where a process pool breaks as a whole and
  which of its runs killed it could only be guessed by trying each again alone;
- CPython 3.11's pool has a race between ``submit`` (which starts a worker) and its
  manager thread cleaning up after a dead worker ("dictionary changed size during
  iteration"). The manager thread dies of it and leaves its workers alive and waiting,
  and the interpreter then hangs at exit joining them: the project's CI, every test
  passed, ran into its 90-minute limit that way (2026-12-24). Here the driver is one
  thread, and every worker it started is stopped, or killed, before it returns.
"""

from __future__ import annotations

import collections
import contextlib
import os
import signal
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tauframe.experiments.executors import Done, RunSpec, execute, worker_init

#: how often a run whose worker died is tried again before it is recorded as failed
RETRIES = 1
#: seconds an interrupted run gets to record that it was (frames.csv, summary.json)
DRAIN_S = 60.0
#: seconds a worker told to stop gets before it is terminated, then killed
STOP_S = 10.0

Target = Callable[[RunSpec, str], dict[str, Any]]


@dataclass
class _Worker:
    process: Any  # a spawn-context multiprocessing.Process
    conn: Any  # the driver's end of its pipe
    spec: RunSpec | None = None  # the run it holds, None while idle


def serve(conn: Any, cancel: Any, target: Target | None) -> None:
    """A worker's life: runs in, results out, until told to stop (None) or the driver
    is gone (end of file). A target that raises fails its run; the worker lives on."""
    worker_init(cancel)
    run = target or execute
    while True:
        try:
            job = conn.recv()
        except (EOFError, OSError):
            return
        if job is None:
            return
        spec, run_dir = job
        try:
            result = run(spec, run_dir)
        except Exception as exc:
            result = {"status": "failed", "error": f"{type(exc).__name__}: {exc}", "wall_s": None}
        try:
            conn.send(result)
        except OSError:  # the driver is gone
            return


def run_local(
    todo: list[RunSpec], out: Path, workers: int, done: Done, target: Target | None = None
) -> None:
    """Run ``todo`` on up to ``workers`` processes, calling ``done`` as each finishes.

    A run whose worker dies is tried again (:data:`RETRIES` times) in another worker
    and then recorded as failed; the other runs carry on. On Ctrl-C (KeyboardInterrupt
    here) no new run starts, the runs in progress are interrupted (SIGINT to their
    workers, for a SIGINT that reached only this process), their results are reported
    as they record them, and the interrupt is raised on.
    """
    import multiprocessing

    ctx = multiprocessing.get_context("spawn")
    cancel = ctx.Event()
    queue = collections.deque(todo)
    tries: dict[str, int] = {}
    pool: list[_Worker] = []

    def start() -> _Worker:
        here, there = ctx.Pipe()
        # daemonic: should the driver itself die, the interpreter ends them, not waits
        process = ctx.Process(
            target=serve, args=(there, cancel, target), name="tauframe-run", daemon=True
        )
        process.start()
        there.close()  # the worker's end lives in the worker: EOF here when it dies
        worker = _Worker(process, here)
        pool.append(worker)
        return worker

    def died(worker: _Worker) -> None:
        pool.remove(worker)
        _reap(worker)
        spec = worker.spec
        if spec is None:
            return
        tries[spec.name] = tries.get(spec.name, 0) + 1
        if tries[spec.name] > RETRIES:
            error = f"worker process died {tries[spec.name]} times (a crash or the memory limit)"
            done(spec, {"status": "failed", "error": error, "wall_s": None})
        else:
            queue.appendleft(spec)  # next, in another process

    #: results read off the pipes and not yet reported: a Ctrl-C inside ``done`` must
    #: not lose the others that finished with it (they are reported before the drain)
    unreported: collections.deque[tuple[RunSpec, dict[str, Any]]] = collections.deque()
    try:
        while queue or _busy(pool):
            while queue and len(_busy(pool)) < workers:
                idle = [w for w in pool if w.spec is None]
                worker = idle[0] if idle else start()
                spec = queue.popleft()
                worker.spec = spec  # before the send: a Ctrl-C after it interrupts this run
                try:
                    worker.conn.send((spec, str(out / "runs" / spec.name)))
                except OSError:  # it died idle: not the run's fault, no try counted
                    worker.spec = None
                    queue.appendleft(spec)
                    died(worker)
                    continue
            for worker, result in _collect(pool, timeout=None):
                if result is None:
                    died(worker)
                else:
                    held, worker.spec = worker.spec, None
                    assert held is not None
                    unreported.append((held, result))
            while unreported:
                done(*unreported.popleft())
    except BaseException:
        cancel.set()
        while unreported:
            done(*unreported.popleft())
        _drain(pool, done)
        raise
    finally:
        _stop(pool)


def _busy(pool: list[_Worker]) -> list[_Worker]:
    return [w for w in pool if w.spec is not None]


def _collect(
    pool: list[_Worker], timeout: float | None
) -> list[tuple[_Worker, dict[str, Any] | None]]:
    """The busy workers that have finished, each with its result, or None for one that
    died holding its run (its pipe closed, or its process ended with nothing sent)."""
    from multiprocessing.connection import wait

    busy = _busy(pool)
    if not busy:
        return []
    ready = set(wait([w.conn for w in busy] + [w.process.sentinel for w in busy], timeout))
    finished: list[tuple[_Worker, dict[str, Any] | None]] = []
    for worker in busy:
        if worker.conn not in ready and worker.process.sentinel not in ready:
            continue
        result: dict[str, Any] | None = None
        if worker.conn.poll():
            with contextlib.suppress(EOFError, OSError):
                result = worker.conn.recv()
        finished.append((worker, result))
    return finished


def _drain(pool: list[_Worker], done: Done) -> None:
    """After Ctrl-C: SIGINT to each busy worker (an idle one ignores it), then their
    results as the interrupted runs record them, for at most :data:`DRAIN_S`."""
    import time

    for worker in _busy(pool):
        if worker.process.pid is not None and worker.process.is_alive():
            with contextlib.suppress(OSError):  # it exited meanwhile
                os.kill(worker.process.pid, signal.SIGINT)
    deadline = time.monotonic() + DRAIN_S
    while _busy(pool) and time.monotonic() < deadline:
        for worker, result in _collect(pool, timeout=max(deadline - time.monotonic(), 0.0)):
            spec, worker.spec = worker.spec, None
            if result is not None and spec is not None:
                done(spec, result)


def _stop(pool: list[_Worker]) -> None:
    """Every worker told to stop, then joined within one shared :data:`STOP_S`; those
    still alive then (a run still going after a drain that ran out) are terminated
    together, and killed if they do not go within 5 s."""
    import time

    for worker in pool:
        with contextlib.suppress(OSError):
            worker.conn.send(None)
    deadline = time.monotonic() + STOP_S
    for worker in pool:
        worker.process.join(max(deadline - time.monotonic(), 0.0))
    for worker in pool:
        if worker.process.is_alive():
            worker.process.terminate()
    for worker in pool:
        _reap(worker, 5.0)
    pool.clear()


def _reap(worker: _Worker, grace: float = 0.0) -> None:
    """Join ``worker`` within ``grace`` seconds, else kill it; close its pipe."""
    worker.process.join(grace)
    if worker.process.is_alive():
        worker.process.kill()
        worker.process.join()
    worker.conn.close()
