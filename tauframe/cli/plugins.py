"""``tauframe plugins``: the registered stages and who provides them."""

from __future__ import annotations

import argparse
from typing import Any


def add_parser(sub: Any) -> None:
    sp = sub.add_parser("plugins", help="list registered stages and who provides them")
    sp.set_defaults(handler=handle)


def handle(args: argparse.Namespace) -> int:
    from tauframe.extend import manager
    from tauframe.io.console import console, stage_rows, stages_table

    rows = stage_rows(manager.load_registry())
    console().print(stages_table(rows, "tauframe stages"))
    return 0
