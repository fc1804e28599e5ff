"""``tauframe analyze CONFIG``: parsing only; the model is :mod:`tauframe.analysis.analyze`."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from tauframe.cli.options import add_set_option


def add_parser(sub: Any) -> None:
    sp = sub.add_parser(
        "analyze",
        help="rest point, eigenvalues and damping of each controller in a corridor",
        description="Linearise each controller of CONFIG in a straight corridor model"
        " (docs/control.md) and report its rest point, eigenvalues and damping.",
    )
    sp.add_argument("config", help="pipeline YAML file")
    add_set_option(sp, "controllers.balance.kf=0.3")
    sp.add_argument(
        "--half-width",
        type=float,
        metavar="R",
        help="corridor half-width in m (default: the platform world's, else 1.0)",
    )
    sp.add_argument("--hfov-deg", type=float, help="horizontal field of view (default 60)")
    sp.add_argument("--width", type=int, help="image width in px (default 640)")
    sp.add_argument(
        "--columns",
        type=int,
        default=1,
        help="image columns averaged per ROI (default 1: its centre, the paper's model)",
    )
    sp.add_argument("--json", action="store_true", help="print JSON instead of text")
    sp.set_defaults(handler=handle)


def handle(args: argparse.Namespace) -> int:
    from tauframe.analysis.analyze import AnalyzeOptions, analyze_command

    options = AnalyzeOptions(
        half_width=args.half_width, hfov_deg=args.hfov_deg, width=args.width, columns=args.columns
    )
    return analyze_command(Path(args.config), list(args.sets), options, as_json=args.json)
