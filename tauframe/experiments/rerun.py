"""``tauframe resupervise RUN... --set KEY=VALUE --rerun OUT``: a control change's
effect on whole runs, simulating only the runs it can change.

Why: a run whose unchanged replay reproduces its log to the last frame, and whose
changed replay decides nothing differently, would repeat itself frame for frame under
the change: the robot would see what it saw and be told what it was told. Its
outcome stands without a frame rendered. Only the runs with a changed decision, and
the few whose unchanged replay parts from the log (so that nothing can be said of
them), need simulating. On the quick form's seed 0 (552 runs) a direction rule
(``classify.sharp_partial``) changed 5 runs and 9 replayed inexactly: 14 simulated.
On the 30 runs of the 135 degree L that a full simulation of the same change had
reached, both lost the same run and no other (docs/ablations.md).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from tauframe.analysis.resupervise import compare, read_run
from tauframe.errors import UserError


@dataclass(frozen=True)
class Planned:
    """One recorded run: whether it must be simulated again, and why."""

    run: Path
    reason: str  # "changed", "inexact" (its replay parts from the log) or "" (stands)
    success: bool  # as recorded
    config: dict[str, Any] = field(repr=False)  # as recorded (config.yaml)


def plan(runs: Sequence[Path], sets: Sequence[str]) -> list[Planned]:
    """Replay each run unchanged and with ``sets``: which ones the change can alter."""
    out = []
    for run in runs:
        config, rows, summary = read_run(run)
        r = compare(config, rows, summary, str(run / "config.yaml"), sets)
        reason = "changed" if r.first_change is not None else ""
        if not reason and r.faithful_until is not None:
            reason = "inexact"
        out.append(Planned(run, reason, bool(summary.get("success")), config))
    return out


def run_name(run: Path) -> str:
    """A rerun's directory name: the recorded run's last three path parts (a sweep's
    cell, world and seed), joined."""
    return "__".join(run.parts[-3:])


def rerun_command(runs: Sequence[Path], sets: Sequence[str], out: Path, workers: int) -> int:
    """Simulate the runs ``sets`` can change into ``out``/runs and report the runs
    gained and lost, counting every other run as recorded."""
    from tauframe.config.overrides import apply_overrides
    from tauframe.experiments.executors import RunSpec
    from tauframe.experiments.local import run_local

    if not sets:
        raise UserError("resupervise --rerun: give at least one --set KEY=VALUE to change")
    planned = plan(runs, sets)
    todo: list[RunSpec] = []
    for p in planned:
        if not p.reason:
            continue
        config = apply_overrides(p.config, list(sets), "--set")
        text = yaml.safe_dump(config, sort_keys=False)
        seed = int(config.get("seed", 0) or 0)
        source = str(p.run / "config.yaml")
        todo.append(RunSpec(run_name(p.run), "rerun", None, seed, {}, text, source))
    stands = [p for p in planned if not p.reason]
    print(
        f"{len(planned)} runs: {len(stands)} stand as recorded (exact replay, no changed"
        f" decision); simulating {len(todo)}"
        f" ({sum(p.reason == 'changed' for p in planned)} changed,"
        f" {sum(p.reason == 'inexact' for p in planned)} inexact) into {out}/runs"
    )
    results: dict[str, dict[str, Any]] = {}

    def done(spec: RunSpec, result: dict[str, Any]) -> None:
        results[spec.name] = result
        print(f"[{len(results)}/{len(todo)}] {spec.name}: {result['status']}", flush=True)

    if todo:
        run_local(todo, out, max(1, workers), done)
    before = sum(p.success for p in planned)
    after = sum(p.success for p in stands)
    gained = lost = failed = 0
    for p in planned:
        if not p.reason:
            continue
        summary = _summary(out / "runs" / run_name(p.run))
        if summary is None:
            failed += 1
            print(f"no result: {p.run}")
            continue
        now = bool(summary.get("success"))
        after += now
        if now != p.success:
            gained, lost = gained + now, lost + (not now)
            verdict = "gained" if now else "lost"
            print(f"{verdict}: {p.run} ({p.reason}): {summary.get('outcome')}")
    print(
        f"successes {before} -> {after} of {len(planned)}: {gained} gained, {lost} lost"
        + (f", {failed} without a result" if failed else "")
    )
    return 1 if failed else 0


def _summary(run_dir: Path) -> dict[str, Any] | None:
    try:
        data = json.loads((run_dir / "summary.json").read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) and data.get("error") is None else None
