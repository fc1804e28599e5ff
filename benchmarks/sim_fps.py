"""Simulation speed: render time per renderer, and closed-loop frames per wall second.

    .venv/bin/python benchmarks/sim_fps.py                 # configs/corridor.yaml
    .venv/bin/python benchmarks/sim_fps.py --config configs/corridor_L.yaml --json fps.json

Render: median ms of ``getCameraImage`` (plus depth linearisation and grey
conversion) along the corridor, for EGL with projective textures, EGL with UV
textures and TinyRenderer. Closed loop: one episode of the config through
``tauframe.session.run_session`` per renderer; ``sim_fps`` is frames / wall seconds from the
first render to the end of the last frame's processing, i.e. what a user sees.
Timings depend on the load of the machine: run it on an otherwise idle one.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any


def render_ms(config: str, renderer: str, texturing: str, n: int) -> dict[str, Any]:
    import numpy as np

    from tauframe.config.model import load
    from tauframe.core.types import Command
    from tauframe.extend.manager import load_registry

    sets = [f"platform.renderer={renderer}", f"platform.egl_texturing={texturing}"]
    cfg: Any = load(config, load_registry(), sets)
    from tauframe.plugins.platforms.pybullet_sim.platform import PybulletPlatform

    plat = PybulletPlatform(cfg.platform)
    wall: list[float] = []
    with plat:
        frames = plat.frames()
        for _ in range(n):
            start = time.perf_counter()
            next(frames)
            wall.append(time.perf_counter() - start)
            plat.apply(Command(1.0, 0.0))
    return {
        "renderer": plat.metrics()["renderer"],
        "texturing": plat.facts()["texturing"],
        "render_ms_median": plat.metrics()["render_ms_median"],
        "frame_ms_median": round(1e3 * float(np.median(wall[5:])), 3),
    }


def closed_loop(config: str, renderer: str) -> dict[str, Any]:
    from tauframe.config.model import dump, load
    from tauframe.core.pipeline import Pipeline
    from tauframe.extend.manager import load_registry
    from tauframe.session import run_session

    registry = load_registry()
    cfg: Any = load(config, registry, [f"platform.renderer={renderer}"])
    pipeline = Pipeline(cfg, registry, config)
    s = run_session(pipeline, Path(tempfile.mkdtemp(prefix="simfps")), dump(cfg))
    keys = ("renderer", "frames", "sim_fps", "render_ms_median", "perception_ms_median", "success")
    return {k: s.get(k) for k in keys}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--config", default="configs/corridor.yaml")
    ap.add_argument("--frames", type=int, default=150, help="frames per render measurement")
    ap.add_argument("--repeat", type=int, default=2, help="closed-loop episodes per renderer")
    ap.add_argument("--json")
    args = ap.parse_args(argv)
    render = [
        render_ms(args.config, r, t, args.frames)
        for r, t in (("egl", "projective"), ("egl", "uv"), ("tiny", "uv"))
    ]
    loops: dict[str, list[dict[str, Any]]] = {}
    for r in ("egl", "tiny"):
        loops[r] = [closed_loop(args.config, r) for _ in range(args.repeat)]
    print(f"{'renderer':>10} {'texturing':>11} {'render ms':>10} {'frame ms':>9}")
    for row in render:
        print(
            f"{row['renderer']:>10} {row['texturing']:>11} {row['render_ms_median']:>10}"
            f" {row['frame_ms_median']:>9}"
        )
    print(
        f"\n{'renderer':>10} {'sim_fps':>8} {'render ms':>10} {'perception ms':>14} {'frames':>7}"
    )
    summary: dict[str, Any] = {}
    for r, rows in loops.items():
        for row in rows:
            print(
                f"{r:>10} {row['sim_fps']:>8} {row['render_ms_median']:>10}"
                f" {row['perception_ms_median']:>14} {row['frames']:>7}"
            )
        summary[r] = statistics.median(row["sim_fps"] for row in rows)
    result = {"config": args.config, "render": render, "closed_loop": loops, "sim_fps": summary}
    print(json.dumps({"sim_fps_median": summary}))
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
