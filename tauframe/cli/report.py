"""``tauframe report PATH``: parsing only; the pages are :mod:`tauframe.analysis.report`."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any


def add_parser(sub: Any) -> None:
    sp = sub.add_parser(
        "report", help="PNGs and a self-contained HTML page of a run or a sweep directory"
    )
    sp.add_argument("path", help="a run directory (frames.csv) or a sweep directory (sweep.json)")
    sp.add_argument("--out", help="the HTML file (default PATH/report.html)")
    sp.add_argument(
        "--roi", help="sweep: ROI of the perceived-versus-true tau figure (default: best covered)"
    )
    sp.set_defaults(handler=handle)


def handle(args: argparse.Namespace) -> int:
    from tauframe.analysis.pages import report_command
    from tauframe.io.writable import check_writable

    out = Path(args.out) if args.out else None
    if Path(args.path).is_dir():  # before the plots: a read-only --out fails in one line
        check_writable("--out" if out else "report", out or Path(args.path) / "report.html")
    return report_command(Path(args.path), out, args.roi)
