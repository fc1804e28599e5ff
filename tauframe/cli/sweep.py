"""``tauframe sweep FILE``: parsing only; the sweep is :mod:`tauframe.experiments.sweep`."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from tauframe.cli.options import add_set_option


def add_parser(sub: Any) -> None:
    sp = sub.add_parser(
        "sweep", help="run a config over variants, worlds and seeds, in parallel, resumably"
    )
    sp.add_argument("sweep", help="sweep YAML file (base config, grid/zip/variants, seeds)")
    sp.add_argument("--out", help="sweep directory (default runs/sweeps/<sweep name>)")
    sp.add_argument("--workers", type=int, metavar="N", help="parallel runs (default: cores)")
    sp.add_argument("--executor", choices=("local", "ray"), default="local")
    sp.add_argument(
        "--address", help="ray: cluster address (default $RAY_ADDRESS, else a local instance)"
    )
    # every run, before the variants' own; seeds, seed_keys, max_runs and metrics
    # change the sweep file itself (--set seeds=3: a quick form of a long sweep)
    add_set_option(sp, "platform.max_time_s=20 or --set seeds=3")
    sp.add_argument("--dry-run", action="store_true", help="validate and list the runs only")
    sp.add_argument("--quiet", action="store_true", help="no progress, no table")
    sp.add_argument(
        "--max-runs", type=int, metavar="N", help="allow up to N runs (default: the file's, 10000)"
    )
    sp.set_defaults(handler=handle)


def handle(args: argparse.Namespace) -> int:
    from tauframe.experiments.sweep import SweepOptions, sweep_command

    options = SweepOptions(
        out=Path(args.out) if args.out else None,
        workers=args.workers,
        executor=args.executor,
        address=args.address,
        sets=tuple(args.sets),
        dry_run=args.dry_run,
        quiet=args.quiet,
        max_runs=args.max_runs,
    )
    return sweep_command(Path(args.sweep), options)
