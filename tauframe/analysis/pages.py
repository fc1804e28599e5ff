"""``tauframe report``: the PNGs and one self-contained HTML page of a run or a sweep.

Why apart from :mod:`tauframe.analysis.report`: the tables are what a sweep writes at
its end and what every tool reads; the page is drawing (matplotlib, base64 images,
HTML), done only when asked. The HTML embeds its PNGs, so the page alone can be
mailed or archived.
"""

from __future__ import annotations

import base64
import html
from pathlib import Path
from typing import Any

from tauframe.analysis.marginals import swept_keys
from tauframe.analysis.report import (
    aggregate,
    flatten,
    fmt_value,
    load_json,
    main_metrics,
    table,
    write_results,
)
from tauframe.errors import DataError, UserError
from tauframe.extend.registry import suggest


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
    summary = load_json(run_dir / "summary.json") if (run_dir / "summary.json").is_file() else {}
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
    manifest = load_json(sweep_dir / "sweep.json")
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
    return _table(["", ""], [[k, fmt_value(v)] for k, v in items])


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
