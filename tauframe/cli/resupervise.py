"""``tauframe resupervise RUN... --set KEY=VALUE``: parsing only; the model is
:mod:`tauframe.analysis.resupervise`."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from tauframe.cli.options import add_set_option


def add_parser(sub: Any) -> None:
    sp = sub.add_parser(
        "resupervise",
        help="re-run a recorded run's supervisor with a changed config, without rendering",
        description="Replay each RUN's supervisor on the ROI readings its frames.csv logged,"
        " unchanged and with the --set changes, and report the first decision that changes"
        " (exact: until then the robot saw what was logged) and, in worlds with a centre"
        " line, whether a changed committed turn now goes the corner's way.",
    )
    sp.add_argument("runs", nargs="+", type=Path, metavar="RUN", help="run directories")
    add_set_option(sp, "supervisor.classify.turn_tau_s=3.5")
    sp.add_argument(
        "--rules",
        action="store_true",
        help="instead: tally, per direction rule, the committed turns near a corner it"
        " chose and how many went the corner's way (the exact part of each replay)",
    )
    sp.add_argument(
        "--rerun",
        type=Path,
        metavar="OUT",
        help="also simulate, into OUT/runs, only the runs the change can alter (a changed"
        " decision, or an inexact replay), and report the runs gained and lost; every"
        " other run's outcome stands as recorded",
    )
    sp.add_argument("--workers", type=int, default=2, help="parallel runs for --rerun (2)")
    sp.set_defaults(handler=handle)


def handle(args: argparse.Namespace) -> int:
    from tauframe.analysis.resupervise import resupervise_command, rules_command

    if args.rules:
        if args.sets:
            from tauframe.errors import UserError

            raise UserError("resupervise: --rules replays the recorded config; drop --set")
        return rules_command(list(args.runs))
    if args.rerun is not None:
        from tauframe.experiments.rerun import rerun_command

        return rerun_command(list(args.runs), list(args.sets), args.rerun, args.workers)
    return resupervise_command(list(args.runs), list(args.sets))
