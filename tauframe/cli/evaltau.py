"""``tauframe eval-tau PATH``: parsing only; the scoring is :mod:`tauframe.analysis.evaltau`."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from tauframe.cli.options import add_set_option


def add_parser(sub: Any) -> None:
    sp = sub.add_parser(
        "eval-tau",
        help="compare tau with the ground truth of a KITTI-style folder",
        description="Run the config's tracker and tau estimator over a recorded folder and"
        " report tau_est / tau_true (median, IQR, count) overall and per ROI; the truth"
        " is Z / v_forward from poses.txt (triangulation) or a frame-0 depth (PnP).",
    )
    sp.add_argument("path", help="folder: images (or image_0/), calib.txt, poses.txt, depth")
    sp.add_argument("--config", help="pipeline YAML (default: the seed pipeline)")
    add_set_option(sp, "tau.derotate=true")
    sp.add_argument("--json", action="store_true", help="print one JSON object")
    sp.add_argument("--camera", metavar="FX,FY,CX,CY", help="intrinsics without calib.txt")
    sp.add_argument(
        "--baseline",
        type=float,
        metavar="M",
        help="stereo baseline for disparity.png (default: from calib.txt P1)",
    )
    sp.add_argument("--fps", type=float, default=10.0, help="frame rate without times.txt")
    sp.add_argument(
        "--speed",
        type=float,
        metavar="M_PER_FRAME",
        help="no poses.txt: assume straight motion at this speed instead of PnP",
    )
    sp.add_argument(
        "--views",
        type=int,
        default=5,
        help="tracked positions triangulated per feature (with poses; >= 2)",
    )
    sp.add_argument(
        "--max-reproj-px",
        type=float,
        default=2.0,
        help="a feature whose 3-D point misses its track by more has no truth",
    )
    sp.add_argument(
        "--parallax-ratio",
        type=float,
        default=3.0,
        metavar="K",
        help="with poses: the evaluator's corner has a truth when its parallax (px) is at"
        " least K times its own rms reprojection residual (0: off)",
    )
    sp.add_argument(
        "--min-parallax-deg",
        type=float,
        default=0.0,
        metavar="DEG",
        help="with poses: and when its rays meet at DEG or more (the old rule: 0.5, ratio 0)",
    )
    sp.add_argument("--max-frames", type=int, metavar="N", help="use the first N frames")
    sp.set_defaults(handler=handle)


def handle(args: argparse.Namespace) -> int:
    from tauframe.analysis.evaltau import EvalOptions, eval_tau_command

    options = EvalOptions(
        config=args.config,
        sets=tuple(args.sets),
        camera=args.camera,
        baseline=args.baseline,
        fps=args.fps,
        speed=args.speed,
        views=args.views,
        max_reproj_px=args.max_reproj_px,
        max_frames=args.max_frames,
        parallax_ratio=args.parallax_ratio,
        min_parallax_deg=args.min_parallax_deg,
    )
    return eval_tau_command(Path(args.path), options, as_json=args.json)
