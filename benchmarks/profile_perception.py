"""cProfile of the framework's perception step on the bench's synthetic sequence.

Where the time of ``tauframe bench`` goes, by function: run it to see that OpenCV's
calls (calcOpticalFlowPyrLK, ORB detect) take ~90 % and tauframe's Python the rest.

    .venv/bin/python benchmarks/profile_perception.py [--set flow.fb_max_px=null] ...
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import sys
from pathlib import Path

import cv2

from tauframe.experiments.bench import (
    BenchOptions,
    bench_config,
    framework_pass,
    parse_size,
    render,
    scene_for,
)
from tauframe.extend.manager import load_registry


def main(argv: list[str]) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--size", default="640x480")
    p.add_argument("--features", type=int, default=300)
    p.add_argument("--frames", type=int, default=200)
    p.add_argument("--config")
    p.add_argument("--set", dest="sets", action="append", default=[])
    p.add_argument("--top", type=int, default=15)
    args = p.parse_args(argv)
    cv2.setNumThreads(1)
    registry = load_registry()
    width, height = parse_size(args.size)
    scene = scene_for(width, height, args.frames)
    options = BenchOptions(
        size=args.size,
        features=args.features,
        frames=args.frames,
        config=Path(args.config) if args.config else None,
        sets=tuple(args.sets),
    )
    config = bench_config(options, registry, scene)
    frames = render(scene, args.frames)
    list(framework_pass(config, registry, frames))  # warm-up
    profile = cProfile.Profile()
    profile.enable()
    list(framework_pass(config, registry, frames))
    profile.disable()
    pstats.Stats(profile).sort_stats("tottime").print_stats(args.top)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
