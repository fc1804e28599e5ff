"""PNG plots of a run directory: trajectory with walls, tau per ROI, commands.

Read from the run directory only (frames.csv and summary.json), so a run can be
plotted again later, or on another machine, without re-running it. matplotlib is
imported inside :func:`plot_run` with the Agg backend: no display is needed and a
command that never plots never pays for the import.
"""

from __future__ import annotations

import csv
import json
import math
import os
import statistics
from pathlib import Path
from typing import Any

from tauframe.errors import DataError

#: tau values above this (s) are drawn at the top edge: far walls read tens of seconds
TAU_CAP_S = 30.0
#: frames.csv column prefix of a ROI's true tau
TRUE_PREFIX = "tau_true_"


def _read(run_dir: Path) -> tuple[dict[str, list[float]], list[dict[str, str]], dict[str, Any]]:
    frames = run_dir / "frames.csv"
    if not frames.is_file():
        raise DataError(f"{run_dir}: no frames.csv (not a run directory?)")
    with frames.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    summary: dict[str, Any] = {}
    path = run_dir / "summary.json"
    if path.is_file():
        try:
            summary = json.loads(path.read_text())
        except json.JSONDecodeError as exc:
            raise DataError(f"{path}: not JSON ({exc.msg} at line {exc.lineno})") from None
    columns: dict[str, list[float]] = {}
    for name in rows[0] if rows else []:
        columns[name] = [_num(r.get(name)) for r in rows]
    return columns, rows, summary


def _num(text: str | None) -> float:
    if text is None or text == "":
        return math.nan
    try:
        return float(text)
    except ValueError:
        return math.nan


def save(fig: Any, out: Path) -> None:
    """A PNG whole or not at all: drawn into a temporary file renamed over ``out``, so
    Ctrl-C while plotting never leaves a truncated image."""
    tmp = out.with_name(f".{out.name}.tmp")
    try:
        fig.savefig(tmp, dpi=100, format="png")
        os.replace(tmp, out)
    finally:
        tmp.unlink(missing_ok=True)


def plot_run(run_dir: Path) -> list[Path]:
    """Write trajectory.png (where poses are known), tau.png and commands.png into
    ``run_dir``; returns the files written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    run_dir = Path(run_dir)
    cols, rows, summary = _read(run_dir)
    written: list[Path] = []
    if not rows:
        return written
    try:
        if "x" in cols and any(math.isfinite(v) for v in cols["x"]):
            written.append(_trajectory(plt, run_dir, cols, summary))
        written.append(_tau(plt, run_dir, cols))
        written.append(_commands(plt, run_dir, cols, rows))
    finally:
        plt.close("all")
    return written


def _trajectory(
    plt: Any, run_dir: Path, cols: dict[str, list[float]], summary: dict[str, Any]
) -> Path:
    platform = summary.get("platform") or {}
    fig, ax = plt.subplots(figsize=(7, 6))
    thickness = platform.get("wall_thickness_m") or 0.1
    for i, (x0, y0, x1, y1) in enumerate(platform.get("walls") or []):
        ax.plot(
            [x0, x1],
            [y0, y1],
            color="0.35",
            lw=max(2.0, 40 * thickness),
            solid_capstyle="butt",
            label="walls" if i == 0 else None,
        )
    centre = platform.get("centreline")
    if centre:
        xs, ys = zip(*centre, strict=True)
        ax.plot(xs, ys, ":", color="0.6", lw=1, label="centre line")
    goal = platform.get("goal")
    if goal:
        (gx0, gy0), (gx1, gy1) = goal
        ax.plot([gx0, gx1], [gy0, gy1], color="tab:green", lw=2, label="goal")
    x, y = cols["x"], cols["y"]
    ax.plot(x, y, color="tab:blue", lw=1.5, label="robot")
    ax.plot(x[0], y[0], "o", color="tab:blue")
    outcome = summary.get("outcome")
    if outcome == "collision":
        ax.plot(x[-1], y[-1], "x", color="tab:red", ms=12, mew=3, label="collision")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    title = f"{platform.get('world', 'trajectory')}: {outcome or ''}"
    if summary.get("centering_rms_m") is not None:
        title += f", centring rms {summary['centering_rms_m']:.3f} m"
    ax.set_title(title)
    ax.legend(loc="best", fontsize=8)
    ax.grid(alpha=0.3)
    out = run_dir / "trajectory.png"
    fig.tight_layout()
    save(fig, out)
    return out


def _tau(plt: Any, run_dir: Path, cols: dict[str, list[float]]) -> Path:
    rois = [c[4:] for c in cols if c.startswith("tau_") and not c.startswith("tau_true_")]
    n = max(1, len(rois))
    fig, axes = plt.subplots(n, 1, figsize=(8, 1.6 * n + 0.8), sharex=True, squeeze=False)
    t = cols["t"]
    for ax, roi in zip(axes[:, 0], rois, strict=False):
        est = [min(v, TAU_CAP_S) for v in cols[f"tau_{roi}"]]
        ax.plot(t, est, ".", ms=2, color="tab:blue", label="estimated")
        true = cols.get(f"tau_true_{roi}")
        if true is not None:
            ax.plot(
                t, [min(v, TAU_CAP_S) for v in true], "-", lw=1, color="tab:orange", label="true"
            )
        ax.set_ylabel(f"tau_{roi} (s)")
        ax.set_ylim(bottom=0)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(loc="upper right", fontsize=8)
    axes[0, 0].set_title(f"tau per ROI (values above {TAU_CAP_S:g} s drawn at the cap)")
    axes[-1, 0].set_xlabel("t (s)")
    out = run_dir / "tau.png"
    fig.tight_layout()
    save(fig, out)
    return out


def _commands(
    plt: Any, run_dir: Path, cols: dict[str, list[float]], rows: list[dict[str, str]]
) -> Path:
    fig, (av, au, al) = plt.subplots(
        3, 1, figsize=(8, 6), sharex=True, gridspec_kw={"height_ratios": [2, 2, 1]}
    )
    t = cols["t"]
    av.plot(t, cols.get("v", [math.nan] * len(t)), color="tab:blue")
    av.set_ylabel("v (m/s)")
    au.plot(t, cols.get("u", [math.nan] * len(t)), color="tab:purple")
    au.axhline(0, color="0.7", lw=0.8)
    au.set_ylabel("u (rad/s)")
    for track, key, cmap in ((1, "law", plt.cm.tab10), (0, "phase", plt.cm.Set2)):
        labels = [r.get(key, "") for r in rows]
        names = sorted(set(labels))
        colours = {n: cmap(i % 8) for i, n in enumerate(names)}
        start = 0
        for i in range(1, len(labels) + 1):
            if i == len(labels) or labels[i] != labels[start]:
                t1 = t[i] if i < len(t) else t[-1]
                al.barh(
                    track, t1 - t[start], left=t[start], height=0.8, color=colours[labels[start]]
                )
                start = i
        for n in names:
            al.barh(track, 0, color=colours[n], label=f"{key}: {n or '-'}")
    al.set_yticks([0, 1], ["phase", "law"])
    al.legend(loc="upper center", bbox_to_anchor=(0.5, -0.5), ncol=4, fontsize=7)
    al.set_xlabel("t (s)")
    for ax in (av, au):
        ax.grid(alpha=0.3)
    av.set_title("commands")
    out = run_dir / "commands.png"
    fig.tight_layout()
    save(fig, out)
    return out


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_sweep_metrics(aggs: list[dict[str, Any]], metrics: list[str], out: Path) -> Path:
    """One bar chart per metric, a bar per variant: the mean with the std as error bar
    (n, the runs that finished, under each bar); the success rate first."""
    plt = _pyplot()
    labels = [a["variant"] + (f"\n@ {a['world']}" if a["world"] else "") for a in aggs]
    panels = ["success_rate", *metrics]
    width = max(4.0, 0.45 * len(aggs) + 1.5)  # per panel; at most ~16 in across
    cols = max(1, min(3, len(panels), int(16 // width)))
    rows = math.ceil(len(panels) / cols)
    worlds = sorted({a["world"] for a in aggs})
    colour = {w: plt.cm.tab10(i) for i, w in enumerate(worlds)}  # one per world
    bars = [colour[a["world"]] for a in aggs]
    fig, axes = plt.subplots(rows, cols, figsize=(width * cols, 3.6 * rows), squeeze=False)
    x = list(range(len(aggs)))
    try:
        for ax, metric in zip(axes.flat, panels, strict=False):
            if metric == "success_rate":
                vals = [100 * (a["success_rate"] or 0.0) for a in aggs]
                ax.bar(x, vals, color=bars, alpha=0.8)
                ax.set_ylim(0, 105)
                ax.set_title("success (%)", fontsize=10)
            else:
                stats = [a.get(metric) for a in aggs]
                means = [s[0] if s else math.nan for s in stats]
                stds = [s[1] if s else 0.0 for s in stats]
                ax.bar(x, means, yerr=stds, capsize=4, color=bars, alpha=0.8)
                for xi, s in zip(x, stats, strict=True):
                    ax.annotate(
                        f"n={s[2] if s else 0}",
                        (xi, 0),
                        ha="center",
                        va="bottom",
                        fontsize=7,
                        color="white" if s else "0.4",
                    )
                ax.set_title(f"{metric} (mean ± std)", fontsize=10)
            ax.set_xticks(x, labels, rotation=30, ha="right", fontsize=7)
            ax.grid(axis="y", alpha=0.3)
        for ax in list(axes.flat)[len(panels) :]:
            ax.axis("off")
        fig.tight_layout()
        save(fig, out)
    finally:
        plt.close(fig)
    return out


def plot_success_by_world(rows: list[dict[str, Any]], keys: list[str], out: Path) -> Path:
    """Success per world, a bar per value of the first small swept key
    (``marginals.split_key``): what a sweep of hundreds of cells is read for, where a
    bar per cell would be hundreds of bars."""
    from tauframe.analysis.marginals import having, split_key, success, values

    plt = _pyplot()
    worlds = values(rows, "world")
    split = split_key(rows, keys)
    groups = values(rows, split) if split else [""]
    fig, ax = plt.subplots(figsize=(max(6.0, 0.9 * len(worlds) + 2.0), 4.0))
    step = 0.8 / len(groups)
    try:
        for j, g in enumerate(groups):
            xs, ys = [], []
            for i, w in enumerate(worlds):
                group = having(rows, "world", w)
                wins, n = success(having(group, split, g) if split else group)
                if n:
                    xs.append(i - 0.4 + step * (j + 0.5))
                    ys.append(100.0 * wins / n)
            ax.bar(xs, ys, width=step, label=f"{split}={g}" if split else None, alpha=0.85)
        names = [w or "(all)" for w in worlds]
        ax.set_xticks(range(len(worlds)), names, rotation=30, ha="right", fontsize=8)
        ax.set_ylim(0, 105)
        ax.set_ylabel("success (%)")
        ax.grid(axis="y", alpha=0.3)
        if split:
            ax.legend(fontsize=8, loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=len(groups))
        fig.tight_layout()
        save(fig, out)
    finally:
        plt.close(fig)
    return out


def tau_pairs(run_dir: Path, roi: str) -> dict[str, list[Any]]:
    """t, perceived tau, true tau, phase and turn rate of one ROI, frame by frame;
    ``turning`` says whether the flow into the frame came from a turn (the command
    of the previous frame, which drove the robot until this one, had u != 0)."""
    cols, rows, _ = _read(run_dir)
    nan = [math.nan] * len(rows)
    u = cols.get("u", nan)
    return {
        "t": cols.get("t", []),
        "per": cols.get(f"tau_{roi}", nan),
        "true": cols.get(f"tau_true_{roi}", nan),
        "phase": [r.get("phase", "") for r in rows],
        "turning": [i > 0 and abs(u[i - 1]) > 1e-9 for i in range(len(rows))],
    }


def best_roi(run_dir: Path) -> str | None:
    """The ROI with the most frames where both its perceived and its true tau exist."""
    cols, _, _ = _read(run_dir)
    best, count = None, 0
    for name in cols:
        if name.startswith(TRUE_PREFIX):
            roi = name[len(TRUE_PREFIX) :]
            both = sum(
                math.isfinite(a) and math.isfinite(b)
                for a, b in zip(cols.get(f"tau_{roi}", []), cols[name], strict=False)
            )
            if both > count:
                best, count = roi, both
    return best


#: the frame sets tau_errors reports (straight / turning: the flow's own motion;
#: sensed_turning: turning outside act phases, the frames a decision may use while the
#: body turns: sense frames under ``steer: spread``, every turning frame in continuous
#: control, only the first sense frame after an act phase under the paper's pulses)
ERROR_PARTS = ("all", "straight", "turning", "sense", "act", "sensed_turning")


def tau_errors(pairs: dict[str, list[Any]]) -> dict[str, Any]:
    """Median |tau_per / tau_true - 1| over all frames, over those whose flow came from
    straight motion or from a turn, over the sense and the act frames, and over the
    turning frames outside act phases (``ERROR_PARTS``)."""
    rel: dict[str, list[float]] = {k: [] for k in ERROR_PARTS}
    rows = zip(pairs["per"], pairs["true"], pairs["phase"], pairs["turning"], strict=True)
    for per, true, phase, turning in rows:
        if math.isfinite(per) and math.isfinite(true) and true > 0:
            e = abs(per / true - 1.0)
            parts = ["all", "turning" if turning else "straight", phase]
            if turning and phase != "act":
                parts.append("sensed_turning")
            for part in parts:
                if part in rel:
                    rel[part].append(e)
    out: dict[str, Any] = {k: (statistics.median(v) if v else None) for k, v in rel.items()}
    out["frames"] = len(rel["all"])
    return out


def plot_tau_compare(
    runs: list[tuple[str, Path]], roi: str | None, out: Path
) -> tuple[Path, dict[str, dict[str, Any]]] | None:
    """Perceived (thin) against true (thick) tau of one ROI, a panel per run, act
    phases shaded (the paper's Fig. 5); None when no run has true tau."""
    if not runs:
        return None
    roi = roi or best_roi(runs[0][1])
    if roi is None:
        return None
    plt = _pyplot()
    fig, axes = plt.subplots(
        len(runs), 1, figsize=(8, 2.6 * len(runs) + 0.6), sharex=True, squeeze=False
    )
    errors: dict[str, dict[str, Any]] = {}
    try:
        for ax, (label, run_dir) in zip(axes[:, 0], runs, strict=True):
            p = tau_pairs(run_dir, roi)
            errors[label] = {"roi": roi, **tau_errors(p)}
            t = p["t"]
            start = None
            for i, phase in enumerate([*p["phase"], ""]):
                if phase == "act" and start is None:
                    start = i
                elif phase != "act" and start is not None:
                    ax.axvspan(
                        t[start],
                        t[min(i, len(t) - 1)],
                        color="0.85",
                        lw=0,
                        label="act" if start == p["phase"].index("act") else None,
                    )
                    start = None
            cap = [min(v, TAU_CAP_S) for v in p["true"]]
            ax.plot(t, cap, "-", lw=3.5, color="tab:orange", alpha=0.8, label="tau_geo (true)")
            per = [min(v, TAU_CAP_S) if v > 0 else math.nan for v in p["per"]]
            ax.plot(t, per, "-", lw=0.9, color="tab:blue", label="tau_per (perceived)")
            e = errors[label]
            parts = [f"{k} {100 * e[k]:.1f} %" for k in ERROR_PARTS if e[k] is not None]
            ax.set_title(f"{label} — median |tau_per/tau_geo - 1|: {', '.join(parts)}", fontsize=9)
            ax.set_ylabel(f"tau_{roi} (s)")
            ax.set_ylim(bottom=0)
            ax.grid(alpha=0.3)
            ax.legend(loc="upper right", fontsize=7)
        axes[-1, 0].set_xlabel("t (s)")
        fig.tight_layout()
        save(fig, out)
    finally:
        plt.close(fig)
    return out, errors
