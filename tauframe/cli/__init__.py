"""The ``tauframe`` command.

User errors (bad config, missing data) print one line per problem and exit 2;
anything else is a bug and exits 1 with its traceback. Subcommands live in
:mod:`tauframe.cli.commands`; this module only parses and dispatches.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import Any

from tauframe import __version__
from tauframe.errors import ConfigError, PluginError, UserError


def add_set_option(sp: argparse.ArgumentParser, example: str = "detector.type=fast") -> None:
    """The ``--set KEY=VALUE`` option every config-taking command shares."""
    sp.add_argument(
        "--set",
        dest="sets",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help=f"override a config value, e.g. --set {example} (value is YAML)",
    )


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="tauframe", description="Tau-based visual navigation: run, replay and ablate."
    )
    p.add_argument("--version", action="version", version=f"tauframe {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def with_config(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("config", help="pipeline YAML file")
        add_set_option(sp)

    run = sub.add_parser("run", help="run a pipeline and write a run directory")
    with_config(run)
    run.add_argument("--out", help="run directory (default runs/<UTC time>-<config name>)")
    run.add_argument("--force", action="store_true", help="allow a non-empty --out")
    run.add_argument("--max-frames", type=int, metavar="N", help="stop after N frames")
    run.add_argument("--quiet", action="store_true", help="no progress bar or summary table")
    run.add_argument(
        "--no-plots", dest="plots", action="store_false", help="skip the PNG plots at the end"
    )
    run.add_argument(
        "--record",
        metavar="FILE.mcap|DIR",
        help="also write the run as a ROS 2 bag (Foxglove, ros2 bag): one .mcap file or a"
        " rosbag2 directory",
    )
    run.add_argument(
        "--video",
        metavar="FILE.mp4",
        help="also write an annotated video of what the robot saw (tracks, flow, ROI taus)",
    )

    val = sub.add_parser("validate", help="check a config and print it resolved")
    with_config(val)
    val.add_argument("--quiet", action="store_true", help="print nothing when valid")

    sub.add_parser("plugins", help="list registered stages and who provides them")
    sub.add_parser("schema", help="print the pipeline's JSON Schema")
    for module in _command_modules():
        module.add_parser(sub)
    return p


#: modules that each add one subcommand: ``add_parser(subparsers)`` registers it with
#: ``set_defaults(handler=...)``; the handler takes the parsed args and returns the
#: exit status. Imported lazily so ``tauframe --help`` stays fast.
COMMAND_MODULES: list[str] = [
    "tauframe.experiments.bench",
    "tauframe.analysis.analyze",
    "tauframe.analysis.evaltau",
    "tauframe.ros.simbridge",
    "tauframe.experiments.sweep",
    "tauframe.analysis.report",
    "tauframe.doctor",
]


def _command_modules() -> list[Any]:
    import importlib

    return [importlib.import_module(name) for name in COMMAND_MODULES]


def main(argv: Sequence[str] | None = None) -> int:
    import logging

    logging.basicConfig(format="tauframe: %(levelname)s: %(message)s", level=logging.WARNING)
    args = _parser().parse_args(argv)
    handler = getattr(args, "handler", None)
    if handler is None:
        from tauframe.cli import commands

        handler = getattr(commands, f"cmd_{args.command.replace('-', '_')}")
    try:
        code: int = handler(args)
        return code
    except ConfigError as exc:
        for line in exc.problems:
            print(f"tauframe: error: {line}", file=sys.stderr)
        return exc.exit_code
    except UserError as exc:
        print(f"tauframe: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except PluginError as exc:
        print(f"tauframe: plugin error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("tauframe: interrupted", file=sys.stderr)
        return 130
    except Exception:
        import traceback

        traceback.print_exc()
        print(
            "tauframe: internal error (a bug: please report it with the traceback above)",
            file=sys.stderr,
        )
        return 1


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
