"""``tauframe bench``: parsing only; the bench is :mod:`tauframe.experiments.bench`."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any

from tauframe.cli.options import add_set_option

if TYPE_CHECKING:
    from tauframe.experiments.bench import BenchOptions


def add_parser(sub: Any) -> None:
    sp = sub.add_parser(
        "bench", help="time the perception step against a bare OpenCV loop on synthetic frames"
    )
    sp.add_argument("--size", default="640x480", help="frame size WIDTHxHEIGHT (640x480)")
    sp.add_argument("--features", type=int, default=300, help="max_features (300)")
    sp.add_argument("--frames", type=int, default=200, help="frames in the sequence (200)")
    sp.add_argument("--threads", type=int, default=1, help="cv2.setNumThreads (1)")
    sp.add_argument("--repeat", type=int, default=3, help="passes of each path; per-frame min (3)")
    sp.add_argument("--json", action="store_true", help="print one JSON object")
    sp.add_argument("--config", help="pipeline YAML (default: the seed pipeline)")
    add_set_option(sp, "flow.fb_max_px=null")
    sp.set_defaults(handler=handle)


def options(args: argparse.Namespace) -> BenchOptions:
    """The parsed arguments as :class:`~tauframe.experiments.bench.BenchOptions`."""
    from tauframe.experiments.bench import BenchOptions

    return BenchOptions(
        size=args.size,
        features=args.features,
        frames=args.frames,
        threads=args.threads,
        repeat=args.repeat,
        config=Path(args.config) if args.config else None,
        sets=tuple(args.sets),
    )


def handle(args: argparse.Namespace) -> int:
    from tauframe.experiments.bench import bench_command

    return bench_command(options(args), as_json=args.json)
