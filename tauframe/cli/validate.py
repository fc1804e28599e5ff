"""``tauframe validate CONFIG``: check a config (with the pipeline's cross-section
checks, without opening the platform) and print it resolved."""

from __future__ import annotations

import argparse
from typing import Any

from tauframe.cli.options import add_set_option


def add_parser(sub: Any) -> None:
    sp = sub.add_parser("validate", help="check a config and print it resolved")
    sp.add_argument("config", help="pipeline YAML file")
    add_set_option(sp)
    sp.add_argument("--quiet", action="store_true", help="print nothing when valid")
    sp.set_defaults(handler=handle)


def handle(args: argparse.Namespace) -> int:
    import sys

    from tauframe.config.model import dump, load
    from tauframe.core.pipeline import Pipeline
    from tauframe.extend import manager

    registry = manager.load_registry()
    config = load(args.config, registry, args.sets)
    Pipeline.check_only(config, registry, args.config)
    if not args.quiet:
        sys.stdout.write(dump(config))
    return 0
