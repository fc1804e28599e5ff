"""``tauframe sweep``: one pipeline over variants x worlds x seeds, run in parallel.

A sweep file names a base config and what to vary; every combination is an
ordinary run directory under the sweep directory, so every tool that reads a run
(``tauframe report``, the plots, ``tauframe run config.yaml``) reads a sweep's runs.
All runs are resolved and validated before the first one starts: a typo in the
sixtieth variant fails in a second, not after an hour. Finished runs (their
``config.yaml`` equal to the resolved config, a summary without error) are skipped
on a restart, so an interrupted or extended sweep only runs what is missing; a run
that fails is recorded (``error.txt``, the ``status`` column) and the others go on.

Runs are independent processes (:mod:`tauframe.experiments.executors`): the ``local``
executor is a spawn-started process pool (a crashing simulator takes down one
worker, not the sweep), ``ray`` submits the same function to a Ray cluster.

The sweep file itself (its model, expansion into validated runs) is
:mod:`tauframe.experiments.sweepfile`; this module runs them.
"""

from __future__ import annotations

import functools
import json
import os
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from tauframe.errors import UserError
from tauframe.experiments.executors import RunSpec, finished
from tauframe.experiments.sweepfile import SweepFile, check_size, expand, read_sweep, split_sets


@dataclass(frozen=True)
class SweepOptions:
    """``tauframe sweep``'s options besides the sweep file (same defaults)."""

    out: Path | None = None  # default runs/sweeps/<sweep name>
    workers: int | None = None  # parallel runs; default: cores
    executor: Literal["local", "ray"] = "local"
    address: str | None = None  # ray: cluster address
    sets: tuple[str, ...] = ()  # every run, before the variants' own
    dry_run: bool = False  # validate and list the runs only
    quiet: bool = False  # no progress, no table
    max_runs: int | None = None  # default: the sweep file's max_runs


def sweep_command(path: Path, opts: SweepOptions) -> int:
    """``tauframe sweep``: 0 when every run finished, 1 when one failed."""
    from tauframe.analysis.report import print_table, write_results
    from tauframe.extend import manager

    if opts.workers is not None and opts.workers < 1:
        raise UserError(f"--workers: must be >= 1 (got {opts.workers})")
    started = time.perf_counter()
    sweep_sets, run_sets = split_sets(opts.sets)
    spec = read_sweep(path, sweep_sets)
    if opts.max_runs is not None and opts.max_runs < 1:
        raise UserError(f"--max-runs: must be >= 1 (got {opts.max_runs})")
    check_size(spec, path, opts.max_runs)  # before the registry: a typo fails at once
    runs = expand(spec, path, manager.load_registry(), run_sets, opts.max_runs)
    out = opts.out if opts.out is not None else Path("runs") / "sweeps" / path.stem
    if out.exists() and not out.is_dir():
        raise UserError(f"--out {out}: exists and is not a directory")
    todo = [r for r in runs if not finished(out / "runs" / r.name, r.config_yaml)]
    workers = min(opts.workers or os.cpu_count() or 1, max(len(todo), 1))
    if not opts.quiet:
        print(
            f"{path}: {len(runs)} runs validated in {time.perf_counter() - started:.1f} s;"
            f" {len(runs) - len(todo)} done, {len(todo)} to run"
            + (f" ({opts.executor}, {workers} workers)" if todo and not opts.dry_run else ""),
            file=sys.stderr,
        )
    if opts.dry_run:
        for r in runs:
            print(f"{'todo' if r in todo else 'done'}  {r.name}  {r.variant}")
        return 0
    from tauframe.io.writable import writing

    with writing("--out", out):  # /proc, a file in the way, read-only, immutable
        out.mkdir(parents=True, exist_ok=True)
        (out / "sweep.yaml").write_text(path.read_text())
        write_manifest(out, path, spec, runs, opts.sets)
    statuses: dict[str, str] = {}
    try:
        if todo:
            _execute(opts, todo, out, workers, statuses)
    finally:
        rows = write_results(out)
    if not opts.quiet:
        print_table(rows, spec.metrics, title=f"sweep {out}")
        print(f"results: {out / 'results.csv'}, {out / 'results.md'}", file=sys.stderr)
    if "interrupted" in statuses.values():
        raise KeyboardInterrupt
    failed = sum(s == "failed" for s in statuses.values())
    if failed:
        print(f"tauframe: {failed} of {len(todo)} runs failed (results.csv)", file=sys.stderr)
        return 1
    return 0


def _execute(
    opts: SweepOptions, todo: list[RunSpec], out: Path, workers: int, statuses: dict[str, str]
) -> None:
    """Run ``todo`` with the chosen executor, a progress bar on a terminal, a line per
    finished run elsewhere (a log), and each failure's error as it happens."""
    from contextlib import ExitStack

    from tauframe.experiments.executors import run_ray
    from tauframe.experiments.local import run_local

    with ExitStack() as stack:
        advance: Callable[[], None] | None = None
        if not opts.quiet and sys.stderr.isatty():
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn

            from tauframe.io.console import console

            bar = stack.enter_context(
                Progress(
                    BarColumn(),
                    MofNCompleteColumn(),
                    TimeElapsedColumn(),
                    console=console(stderr=True),
                )
            )
            task = bar.add_task("runs", total=len(todo))
            advance = functools.partial(bar.advance, task)

        def done(run: RunSpec, result: dict[str, Any]) -> None:
            statuses[run.name] = result["status"]
            if result["status"] == "failed":
                print(f"failed: {run.name}: {result['error']}", file=sys.stderr)
            if advance is not None:
                advance()
            elif not opts.quiet:
                n, wall = len(statuses), result.get("wall_s")
                print(
                    f"[{n}/{len(todo)}] {run.name}: {result['status']} ({wall} s)", file=sys.stderr
                )

        if opts.executor == "ray":
            run_ray(todo, out, opts.workers, opts.address, done)
        else:
            run_local(todo, out, workers, done)


def write_manifest(
    out: Path, path: Path, spec: SweepFile, runs: list[RunSpec], sets: Sequence[str]
) -> None:
    """sweep.json: which runs make up the sweep (a folder may hold stale runs of an
    older version of the file), what each varies, and the results.md metrics."""
    manifest = {
        "sweep": str(path),
        "description": spec.description,
        "base": spec.base,
        "sets": list(sets),
        "metrics": spec.metrics,
        "worlds": list(spec.worlds or []),
        "runs": [
            {
                "name": r.name,
                "variant": r.variant,
                "world": r.world,
                "seed": r.seed,
                "params": r.params,
            }
            for r in runs
        ],
    }
    (out / "sweep.json").write_text(json.dumps(manifest, indent=2, default=str) + "\n")
