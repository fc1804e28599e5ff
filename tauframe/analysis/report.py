"""A sweep's results tables: ``results.csv`` and ``results.md``, read from its runs.

The pages and PNGs of ``tauframe report`` are :mod:`tauframe.analysis.pages`.
Everything is read from the directories (frames.csv, summary.json; a sweep's
sweep.json and its runs), never re-run, so a sweep can be reported while it is
still running, or on another machine. The sweep's ``results.csv`` has one row per
run (variant, world, seed, status, the swept values and every scalar of its
summary.json); ``results.md`` one row per variant with mean ± std over the runs
that finished and the success rate over all of them (a failed run counts as a
failure, not as a missing value). The HTML embeds its PNGs (base64), so the page
alone can be mailed or archived.
"""

from __future__ import annotations

import csv
import json
import math
import statistics
from pathlib import Path
from typing import Any

from tauframe.analysis.failures import attribute, failure_table, stall_line
from tauframe.analysis.marginals import marginal_lines, swept_keys
from tauframe.errors import DataError

#: results.md / bar-chart columns when the sweep file names none (those present)
MAIN_METRICS = (
    "time_to_goal_s",
    "sim_time_s",
    "centering_rms_m",
    "min_wall_distance_m",
    "tau_rel_error_median",
    "perception_ms_median",
)
#: summary.json sections that describe the run rather than measure it
NOT_METRICS = {"platform", "versions", "interrupted", "error", "error_stage", "seed", "camera"}


def load_json(path: Path) -> dict[str, Any]:
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise DataError(f"{path}: not JSON ({exc.msg} at line {exc.lineno})") from None
    if not isinstance(data, dict):
        raise DataError(f"{path}: expected a JSON object")
    return data


def flatten(summary: dict[str, Any]) -> dict[str, Any]:
    """The scalars of a summary; counters (law_counts, ...) as ``law_counts.balance``."""
    out: dict[str, Any] = {}
    for key, value in summary.items():
        if key in NOT_METRICS:
            continue
        if isinstance(value, dict):
            for k, v in value.items():
                if isinstance(v, int | float | str | bool) or v is None:
                    out[f"{key}.{k}"] = v
        elif not isinstance(value, list):
            out[key] = value
    if summary.get("outcome") is not None and "sim_time_s" in summary:
        # the time of the runs that got there: a timeout's 60 s is not a time to goal
        out["time_to_goal_s"] = summary["sim_time_s"] if summary["outcome"] == "goal" else None
    return out


def collect(sweep_dir: Path) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """The manifest and one row per run of the sweep, finished or not."""
    path = sweep_dir / "sweep.json"
    if not path.is_file():
        raise DataError(f"{sweep_dir}: no sweep.json (not a sweep directory?)")
    manifest = load_json(path)
    rows = []
    for run in manifest.get("runs", []):
        folder = sweep_dir / "runs" / run["name"]
        row: dict[str, Any] = {
            "variant": run["variant"],
            "world": run.get("world") or "",
            "seed": run["seed"],
            "status": "missing",
            "error": "",
            "run": run["name"],
        }
        row.update({k: _text(v) for k, v in (run.get("params") or {}).items()})
        done = (folder / "summary.json").is_file()
        summary = load_json(folder / "summary.json") if done else {}
        if done:
            row["status"] = "ok"
            if summary.get("interrupted"):
                row["status"] = "interrupted"
            if summary.get("error"):
                stage = summary.get("error_stage")
                where = f" (raised in {stage})" if stage else ""
                row["status"], row["error"] = "failed", f"{summary['error']}{where}"
            row.update(flatten(summary))
            row.update(roi_errors(folder))
            if row["status"] == "ok":
                why = attribute(folder, summary)
                row["failure"] = why.kind or ""
                row["turns_judged"], row["wrong_way_turns"] = why.turns, why.wrong_way
                row["stalled_s"] = why.stalled_s
        elif (folder / "error.txt").is_file():
            lines = (folder / "error.txt").read_text().strip().splitlines()
            row["status"], row["error"] = "failed", lines[-1] if lines else "failed"
        rows.append(row)
    return manifest, rows


def roi_errors(run_dir: Path) -> dict[str, Any]:
    """Per ROI with true tau: median |tau / tau_true - 1| over all frames
    (``tau_err_<roi>``) and over the frame sets of :func:`tauframe.analysis.plots.tau_errors`
    that have frames (``tau_err_<roi>_turning``, ``_straight``, ``_sense``, ``_act``)."""
    from tauframe.analysis.plots import ERROR_PARTS, TRUE_PREFIX, tau_errors, tau_pairs

    if not (run_dir / "frames.csv").is_file():
        return {}
    with (run_dir / "frames.csv").open(newline="") as fh:
        header = next(csv.reader(fh), [])
    out: dict[str, Any] = {}
    for roi in (c[len(TRUE_PREFIX) :] for c in header if c.startswith(TRUE_PREFIX)):
        errors = tau_errors(tau_pairs(run_dir, roi))
        for part in ERROR_PARTS:
            if errors[part] is not None:
                suffix = "" if part == "all" else f"_{part}"
                out[f"tau_err_{roi}{suffix}"] = round(errors[part], 5)
    return out


def _text(value: Any) -> str:
    return value if isinstance(value, str) else json.dumps(value)


def _num(value: Any) -> float | None:
    if isinstance(value, bool):
        return float(value)
    if isinstance(value, int | float) and math.isfinite(value):
        return float(value)
    return None


def aggregate(rows: list[dict[str, Any]], metrics: list[str]) -> list[dict[str, Any]]:
    """Per variant (and world): runs, failures, success rate, mean and std per metric."""
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for row in rows:
        groups.setdefault((row["variant"], row["world"]), []).append(row)
    out = []
    for (variant, world), group in groups.items():
        ok = [r for r in group if r["status"] == "ok"]
        wins = [bool(r.get("success", True)) for r in ok]
        agg: dict[str, Any] = {
            "variant": variant,
            "world": world,
            "runs": len(group),
            "failed": sum(r["status"] == "failed" for r in group),
            "missing": sum(r["status"] in ("missing", "interrupted") for r in group),
            "success_rate": sum(wins) / len(group) if group else None,
        }
        for m in metrics:
            vals = [v for r in ok if (v := _num(r.get(m))) is not None]
            agg[m] = (
                (
                    statistics.fmean(vals),
                    statistics.stdev(vals) if len(vals) > 1 else 0.0,
                    len(vals),
                )
                if vals
                else None
            )
        out.append(agg)
    return out


def main_metrics(rows: list[dict[str, Any]], wanted: list[str] | None) -> list[str]:
    """The sweep file's ``metrics``, else the main metrics that some run has."""
    if wanted:
        return list(wanted)
    present = {k for r in rows for k, v in r.items() if _num(v) is not None}
    return [m for m in MAIN_METRICS if m in present]


def fmt_value(value: Any) -> str:
    if value is None:
        return "–"
    if isinstance(value, tuple):
        mean, std, _ = value
        return f"{mean:.4g} ± {std:.2g}"
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def table(aggs: list[dict[str, Any]], metrics: list[str]) -> tuple[list[str], list[list[str]]]:
    """Header and cells of the per-variant table (results.md, the terminal, HTML)."""
    worlds = any(a["world"] for a in aggs)
    head = ["variant", *(["world"] if worlds else []), "runs", "failed", "success"]
    head += [f"{m} (mean ± std)" for m in metrics]
    cells = []
    for a in aggs:
        rate = "–" if a["success_rate"] is None else f"{100 * a['success_rate']:.0f} %"
        row = [
            a["variant"],
            *([a["world"]] if worlds else []),
            str(a["runs"]),
            str(a["failed"]),
            rate,
        ]
        cells.append(row + [fmt_value(a[m]) for m in metrics])
    return head, cells


def write_results(sweep_dir: Path) -> list[dict[str, Any]]:
    """results.csv (one row per run) and results.md (one row per variant)."""
    manifest, rows = collect(sweep_dir)
    columns: dict[str, None] = {}
    for row in rows:
        columns.update(dict.fromkeys(row))
    with (sweep_dir / "results.csv").open("w", newline="") as fh:
        writer = csv.DictWriter(fh, list(columns), restval="")
        writer.writeheader()
        writer.writerows({k: _cell(v) for k, v in r.items()} for r in rows)
    metrics = main_metrics(rows, manifest.get("metrics"))
    head, cells = table(aggregate(rows, metrics), metrics)
    lines = [f"# {manifest.get('sweep', sweep_dir)}", ""]
    if manifest.get("description"):
        lines += [str(manifest["description"]).strip(), ""]
    lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(c) + " |" for c in cells]
    lines += [
        "",
        "success: runs that reached the goal (or finished, without a goal) over all runs;",
    ]
    lines += ["mean ± std over the runs that finished. One row per run: results.csv.", ""]
    lines += marginal_lines(rows, swept_keys(manifest))
    lines += failure_lines(rows)
    (sweep_dir / "results.md").write_text("\n".join(lines))
    return rows


def failure_lines(rows: list[dict[str, Any]]) -> list[str]:
    """results.md's "Failures by kind" (tauframe.analysis.failures), when a run failed,
    and the committed turns that went against the world's corner."""
    lines: list[str] = []
    head, cells = failure_table(rows)
    if cells:
        lines += ["## Failures by kind", ""]
        lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        lines += ["| " + " | ".join(c) + " |" for c in cells]
        lines += [""]
    judged = sum(int(r.get("turns_judged") or 0) for r in rows)
    if judged:
        wrong = sum(int(r.get("wrong_way_turns") or 0) for r in rows)
        lines += [
            f"Committed turns near a corner: {judged}; against the corner's way: {wrong}"
            f" ({100.0 * wrong / judged:.1f} %).",
            "",
        ]
    stalls = stall_line(rows)
    return [*lines, stalls, ""] if stalls else lines


def _cell(value: Any) -> Any:
    return "" if value is None else value


def print_table(rows: list[dict[str, Any]], wanted: list[str] | None, title: str) -> None:
    from rich.table import Table

    from tauframe.io.console import console

    metrics = main_metrics(rows, wanted)
    head, cells = table(aggregate(rows, metrics), metrics)
    t = Table(title=title)
    for h in head:
        t.add_column(h.replace(" (mean ± std)", ""), overflow="fold")
    for c in cells:
        t.add_row(*c)
    console().print(t)
