"""Arguments several commands share: a config's ``--set`` overrides."""

from __future__ import annotations

import argparse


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
