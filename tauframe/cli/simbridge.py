"""``tauframe sim-bridge CONFIG``: parsing only; the bridge is :mod:`tauframe.ros.simbridge`."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from tauframe.cli.options import add_set_option


def add_parser(sub: Any) -> None:
    sp = sub.add_parser(
        "sim-bridge",
        help="run the config's simulated robot (platform.sim) as a ROS 2 robot over DDS",
    )
    sp.add_argument("config", help="pipeline YAML whose platform is a ROS 2 robot (jackal)")
    add_set_option(sp, "platform.domain_id=42")
    sp.add_argument("--out", help="also write the episode metrics to this JSON file")
    sp.add_argument(
        "--realtime",
        action="store_true",
        help="publish at the simulator's frame rate and apply the latest command,"
        " instead of waiting for the command answering each frame",
    )
    sp.add_argument(
        "--step-timeout",
        type=float,
        default=2.0,
        metavar="S",
        help="lockstep: apply zero velocity when no command came within S seconds",
    )
    sp.add_argument(
        "--connect-timeout",
        type=float,
        default=30.0,
        metavar="S",
        help="give up when no robot subscribes to the camera topic within S seconds",
    )
    sp.add_argument("--quiet", action="store_true", help="do not print the metrics")
    sp.set_defaults(handler=handle)


def handle(args: argparse.Namespace) -> int:
    from tauframe.ros.simbridge import BridgeOptions, sim_bridge_command

    options = BridgeOptions(
        out=Path(args.out) if args.out else None,
        realtime=args.realtime,
        step_timeout_s=args.step_timeout,
        connect_timeout_s=args.connect_timeout,
        quiet=args.quiet,
    )
    return sim_bridge_command(Path(args.config), list(args.sets), options)
