"""Closed-loop episodes of one config over N seeds: success rate and episode metrics.

    .venv/bin/python benchmarks/sim_seeds.py configs/corridor.yaml --seeds 20
    .venv/bin/python benchmarks/sim_seeds.py configs/corridor_L.yaml --seeds 20 --jobs 2 \
        --set platform.renderer=tiny --json out.json

Each seed sets both the pipeline's ``seed`` and ``platform.seed`` (textures and
start jitter). Episodes run in-process through ``tauframe.session.run_session``, so
the figures are those of ``tauframe run``. Besides summary.json's metrics it
reports ``tau_err_straight``: the median over frames of the per-feature median
|tau / tau_true - 1|, counting only frames whose flow comes from straight motion
(|yaw rate| < 0.01 rad/s over the step into the frame) on a straight part of the
world, which is where the paper trusts tau.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

#: a yaw rate below this over the interval counts as straight motion (the dynamic
#: robot never turns at exactly zero)
STRAIGHT_RAD_S = 0.01

KEYS = (
    "success",
    "outcome",
    "sim_time_s",
    "path_length_m",
    "centering_rms_m",
    "min_wall_distance_m",
    "tau_rel_error_median",
    "tau_err_straight",
    "sim_fps",
    "render_ms_median",
    "perception_ms_median",
    "renderer",
)


def run_seed(config: str, seed: int, sets: list[str], out: str | None) -> dict[str, Any]:
    from tauframe.config.model import dump, load
    from tauframe.core.pipeline import FrameResult, Pipeline
    from tauframe.extend.manager import load_registry
    from tauframe.io.runlog import true_tau
    from tauframe.session import run_session

    registry = load_registry()
    cfg: Any = load(config, registry, [*sets, f"seed={seed}", f"platform.seed={seed}"])
    pipeline = Pipeline(cfg, registry, config)
    folder = Path(out) / f"seed{seed:03d}" if out else Path(tempfile.mkdtemp(prefix="simseed"))
    straight: list[float] = []

    def on_frame(r: FrameResult) -> None:
        truth: Any = r.frame.truth
        if truth is None or getattr(truth, "lateral_offset", None) is None:
            return
        if abs(getattr(truth, "yaw_rate", 1.0)) > STRAIGHT_RAD_S:
            return
        tt = true_tau(r)
        if tt is None or not len(tt):
            return
        ok = np.isfinite(tt) & (tt > 0)
        if ok.any():
            straight.append(float(np.median(np.abs(r.tau.tau[ok] / tt[ok] - 1.0))))

    start = time.perf_counter()
    summary = run_session(pipeline, folder, dump(cfg), sinks=[on_frame])
    if summary["interrupted"]:  # the run directory is complete; stop the benchmark
        raise KeyboardInterrupt
    summary["tau_err_straight"] = round(float(np.median(straight)), 5) if straight else None
    summary["wall_s"] = round(time.perf_counter() - start, 2)
    summary["seed"] = seed
    return {k: summary.get(k) for k in (*KEYS, "seed", "wall_s", "frames")}


def aggregate(rows: list[dict[str, Any]]) -> dict[str, Any]:
    def med(key: str) -> float | None:
        vals = [r[key] for r in rows if isinstance(r.get(key), int | float)]
        return round(statistics.median(vals), 4) if vals else None

    def worst(key: str, fn: Any) -> float | None:
        vals = [r[key] for r in rows if isinstance(r.get(key), int | float)]
        return round(fn(vals), 4) if vals else None

    return {
        "n": len(rows),
        "success_rate": round(sum(bool(r["success"]) for r in rows) / max(len(rows), 1), 4),
        "outcomes": {o: sum(r["outcome"] == o for r in rows) for o in {r["outcome"] for r in rows}},
        "centering_rms_m_median": med("centering_rms_m"),
        "centering_rms_m_max": worst("centering_rms_m", max),
        "min_wall_distance_m_min": worst("min_wall_distance_m", min),
        "tau_rel_error_median_median": med("tau_rel_error_median"),
        "tau_err_straight_median": med("tau_err_straight"),
        "sim_fps_median": med("sim_fps"),
        "render_ms_median": med("render_ms_median"),
        "perception_ms_median": med("perception_ms_median"),
        "renderers": sorted({str(r["renderer"]) for r in rows}),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("config")
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--first", type=int, default=0, help="first seed")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--out", help="keep each seed's run directory under this folder")
    ap.add_argument("--json", help="write rows and aggregate to this file")
    args = ap.parse_args(argv)
    seeds = list(range(args.first, args.first + args.seeds))
    if args.jobs > 1:
        from tauframe.experiments.executors import SINGLE_THREAD

        os.environ.update(SINGLE_THREAD)  # inherited by the workers: no thread fights
        with ProcessPoolExecutor(args.jobs) as pool:
            futures = [pool.submit(run_seed, args.config, s, args.sets, args.out) for s in seeds]
            rows = [f.result() for f in futures]
    else:
        rows = [run_seed(args.config, s, args.sets, args.out) for s in seeds]
    cols = ("seed", *KEYS[:-1], "frames", "wall_s")
    print(" ".join(f"{c[:12]:>12}" for c in cols))
    for r in rows:
        print(" ".join(f"{_cell(r.get(c)):>12}" for c in cols))
    agg = aggregate(rows)
    result = {"config": args.config, "sets": args.sets, "aggregate": agg, "rows": rows}
    print(json.dumps(agg, indent=2))
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2) + "\n")
    return 0


def _cell(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


if __name__ == "__main__":
    sys.exit(main())
