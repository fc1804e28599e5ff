"""The ``tauframe`` command.

User errors (bad config, missing data) print one line per problem and exit 2;
anything else is a bug and exits 1 with its traceback. Each subcommand is one module
of this package (:data:`COMMANDS`) that only parses: its ``add_parser(subparsers)``
registers the command with ``set_defaults(handler=...)``, and the handler converts
the parsed arguments to typed ones and calls the logic, which lives outside the CLI
and is imported when the command runs. So ``tauframe --help`` loads no numpy,
OpenCV or pydantic.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from tauframe import __version__
from tauframe.errors import ConfigError, PluginError, UserError

#: one module per subcommand, in the order ``tauframe --help`` lists them
COMMANDS: tuple[str, ...] = (
    "run",
    "validate",
    "plugins",
    "schema",
    "bench",
    "analyze",
    "evaltau",
    "simbridge",
    "sweep",
    "report",
    "resupervise",
    "doctor",
)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="tauframe", description="Tau-based visual navigation: run, replay and ablate."
    )
    p.add_argument("--version", action="version", version=f"tauframe {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"{__name__}.{name}").add_parser(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    import logging

    logging.basicConfig(format="tauframe: %(levelname)s: %(message)s", level=logging.WARNING)
    args = build_parser().parse_args(argv)
    try:
        code: int = args.handler(args)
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
    except BrokenPipeError:
        # the reader went away (`tauframe schema | head`): not an error of ours; stdout
        # is pointed at devnull so the interpreter's final flush does not fail again
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except Exception as exc:
        import traceback

        traceback.print_exc()
        stage = getattr(exc, "tauframe_stage", None)  # set where a run's stage raised
        if stage is not None:
            print(
                f"tauframe: error in {stage}: a bug in that plugin (please report it to its"
                " author with the traceback above)",
                file=sys.stderr,
            )
            return 1
        print(
            "tauframe: internal error (a bug: please report it with the traceback above)",
            file=sys.stderr,
        )
        return 1
