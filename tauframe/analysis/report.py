"""``tauframe report``: the PNGs and one self-contained HTML page of a run or a sweep.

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

import base64
import csv
import html
import json
import math
import statistics
from pathlib import Path
from typing import Any

from tauframe.analysis.failures import attribute, failure_table, stall_line
from tauframe.analysis.marginals import marginal_lines, swept_keys
from tauframe.errors import DataError, UserError
from tauframe.extend.registry import suggest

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


def _load_json(path: Path) -> dict[str, Any]:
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
    manifest = _load_json(path)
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
        summary = _load_json(folder / "summary.json") if done else {}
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


def _fmt(value: Any) -> str:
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
        cells.append(row + [_fmt(a[m]) for m in metrics])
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


# --- HTML -------------------------------------------------------------------------------


def report_command(path: Path, out: Path | None = None, roi: str | None = None) -> int:
    """``tauframe report``: the page of a run or a sweep (default PATH/report.html),
    whose path it prints; ``roi`` picks the sweep's perceived-versus-true tau ROI."""
    out = out if out is not None else path / "report.html"
    if (path / "sweep.json").is_file():
        report_sweep(path, out, roi)
    elif (path / "frames.csv").is_file():
        if roi is not None:
            raise UserError(f"--roi {roi}: picks a sweep's tau figure; {path} is one run")
        report_run(path, out)
    elif not path.is_dir():
        raise DataError(f"{path}: no such directory")
    else:
        raise DataError(f"{path}: not a run directory (frames.csv) nor a sweep (sweep.json)")
    print(out)
    return 0


def report_run(run_dir: Path, out: Path) -> Path:
    """The run's plots (written next to its files) and one HTML page of them."""
    from tauframe.analysis.plots import plot_run

    pngs = plot_run(run_dir)
    summary = _load_json(run_dir / "summary.json") if (run_dir / "summary.json").is_file() else {}
    facts = summary.get("platform") or {}
    keys = ("type", "world", "renderer", "size", "fps", "texture")
    head = [(k, facts[k]) for k in keys if facts.get(k) is not None]
    body = [_kv_table([*((f"platform.{k}", v) for k, v in head), *flatten(summary).items()])]
    body += [_img(p) for p in pngs]
    _page(out, f"run {run_dir}", body)
    return out


#: a sweep page draws a bar per cell up to this many cells, else success by world
MAX_BARS = 40
#: and the perceived-against-true tau figure for at most this many cells
MAX_TAU_PANELS = 8


def report_sweep(sweep_dir: Path, out: Path, roi: str | None = None) -> Path:
    """results.csv/md refreshed, a bar chart per metric, perceived against true tau per
    variant (its first finished run), and the HTML page of all of it."""
    from tauframe.analysis.plots import plot_success_by_world, plot_sweep_metrics, plot_tau_compare

    rows = write_results(sweep_dir)
    manifest = _load_json(sweep_dir / "sweep.json")
    metrics = main_metrics(rows, manifest.get("metrics"))
    aggs = aggregate(rows, metrics)
    head, cells = table(aggs, metrics)
    body = [f"<p>{html.escape(str(manifest.get('description') or ''))}</p>", _table(head, cells)]
    failed = [
        [r["run"], r["error"] or "(no error recorded)"] for r in rows if r["status"] == "failed"
    ]
    if failed:  # in view, not only in the folded per-run table: why they failed
        body += [f"<h2>{len(failed)} failed runs</h2>", _table(["run", "error"], failed)]
    if len(aggs) <= MAX_BARS:
        body.append(_img(plot_sweep_metrics(aggs, metrics, sweep_dir / "metrics.png")))
    else:  # a bar per cell would be unreadable (the robustness suite: 552 of them)
        png = plot_success_by_world(rows, swept_keys(manifest), sweep_dir / "success_by_world.png")
        body += [
            f"<p>{len(aggs)} cells: success by world instead of a bar per cell.</p>",
            _img(png),
        ]
    firsts: dict[str, Path] = {}
    for r in sorted(rows, key=lambda r: r["seed"]):
        label = r["variant"] + (f" @ {r['world']}" if r["world"] else "")
        if r["status"] == "ok" and label not in firsts:
            firsts[label] = sweep_dir / "runs" / r["run"]
    if len(firsts) > MAX_TAU_PANELS:
        body.append(
            f"<p>Perceived against true tau: the first {MAX_TAU_PANELS} of {len(firsts)} cells.</p>"
        )
        firsts = dict(list(firsts.items())[:MAX_TAU_PANELS])
    if roi is not None and firsts:
        check_roi(roi, next(iter(firsts.values())))
    compared = plot_tau_compare(list(firsts.items()), roi, sweep_dir / "tau_compare.png")
    if compared is not None:
        png, errors = compared
        body.append(_table(*tau_error_table(errors)))
        body.append(_img(png))
    per_run = [[str(r.get(k, "")) for k in ("run", "status", "error", *metrics)] for r in rows]
    details = _table(["run", "status", "error", *metrics], per_run)
    body.append(f"<details><summary>{len(rows)} runs</summary>{details}</details>")
    _page(out, f"sweep {manifest.get('sweep', sweep_dir)}", body)
    return out


def check_roi(roi: str, run_dir: Path) -> None:
    """``--roi`` must name a ROI the runs logged (a typo drew no figure, silently)."""
    header = (run_dir / "frames.csv").open(newline="").readline().strip().split(",")
    names = [c[4:] for c in header if c.startswith("tau_") and not c.startswith("tau_true_")]
    if roi not in names:
        raise UserError(
            f"--roi {roi}: not a ROI of this sweep's runs{suggest(roi, names)}"
            f" (ROIs: {', '.join(names) or 'none'})"
        )


def tau_error_table(errors: dict[str, dict[str, Any]]) -> tuple[list[str], list[list[str]]]:
    """Median |tau_perceived / tau_true - 1| per variant: all frames, sense, act."""
    head = ["variant", "ROI", "frames", "error, all frames", "sense frames", "act frames"]
    cells = []
    for label, e in errors.items():
        pct = [
            ("–" if e.get(k) is None else f"{100 * e[k]:.1f} %") for k in ("all", "sense", "act")
        ]
        cells.append([label, e["roi"], str(e["frames"]), *pct])
    return head, cells


def _img(path: Path) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return (
        f'<figure><img alt="{html.escape(path.name)}" src="data:image/png;base64,{data}"></figure>'
    )


def _table(head: list[str], cells: list[list[str]]) -> str:
    th = "".join(f"<th>{html.escape(h)}</th>" for h in head)
    trs = "".join(
        "<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>" for row in cells
    )
    return f"<table><thead><tr>{th}</tr></thead><tbody>{trs}</tbody></table>"


def _kv_table(items: list[tuple[str, Any]]) -> str:
    return _table(["", ""], [[k, _fmt(v)] for k, v in items])


STYLE = (
    "body{font-family:sans-serif;margin:2em;max-width:1100px}"
    "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #ccc;padding:3px 8px;"
    "text-align:left;font-size:90%}img{max-width:100%}"
)


def _page(out: Path, title: str, body: list[str]) -> None:
    t = html.escape(title)
    text = (
        f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{t}</title>"
        f"<style>{STYLE}</style></head><body><h1>{t}</h1>{''.join(body)}</body></html>\n"
    )
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text)
