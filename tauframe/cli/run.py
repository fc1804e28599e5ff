"""``tauframe run CONFIG``: parsing only; the run is :func:`tauframe.session.run_config`."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from tauframe.cli.options import add_set_option


def add_parser(sub: Any) -> None:
    sp = sub.add_parser("run", help="run a pipeline and write a run directory")
    sp.add_argument("config", help="pipeline YAML file")
    add_set_option(sp)
    sp.add_argument("--out", help="run directory (default runs/<UTC time>-<config name>)")
    sp.add_argument(
        "--force", action="store_true", help="allow a non-empty --out; overwrite a --video file"
    )
    sp.add_argument("--max-frames", type=int, metavar="N", help="stop after N frames")
    sp.add_argument("--quiet", action="store_true", help="no progress bar or summary table")
    sp.add_argument(
        "--no-plots", dest="plots", action="store_false", help="skip the PNG plots at the end"
    )
    sp.add_argument(
        "--record",
        metavar="FILE.mcap|DIR",
        help="also write the run as a ROS 2 bag (Foxglove, ros2 bag): one .mcap file or a"
        " rosbag2 directory",
    )
    sp.add_argument(
        "--video",
        metavar="FILE.mp4",
        help="also write an annotated video of what the robot saw (tracks, flow, ROI taus)",
    )
    sp.set_defaults(handler=handle)


def handle(args: argparse.Namespace) -> int:
    from tauframe.session import RunOptions, run_config

    options = RunOptions(
        out=Path(args.out) if args.out else None,
        force=args.force,
        max_frames=args.max_frames,
        quiet=args.quiet,
        plots=args.plots,
        record=Path(args.record) if args.record else None,
        video=Path(args.video) if args.video else None,
    )
    return run_config(Path(args.config), list(args.sets), options)
