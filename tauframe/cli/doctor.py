"""``tauframe doctor``: parsing only; the checks are :mod:`tauframe.doctor`."""

from __future__ import annotations

import argparse
from typing import Any


def add_parser(sub: Any) -> None:
    from tauframe.doctor import PROBE_TIMEOUT_S  # stdlib only: cheap for --help

    sp = sub.add_parser("doctor", help="show what this installation can do")
    sp.add_argument("--json", action="store_true", help="print the report as JSON")
    sp.add_argument(
        "--timeout",
        type=float,
        default=PROBE_TIMEOUT_S,
        metavar="S",
        help=f"give each subprocess probe this long (default {PROBE_TIMEOUT_S:g} s)",
    )
    sp.set_defaults(handler=handle)


def handle(args: argparse.Namespace) -> int:
    from tauframe.doctor import doctor_command

    return doctor_command(args.timeout, as_json=args.json)
