"""``tauframe schema``: the pipeline's JSON Schema, with every installed stage."""

from __future__ import annotations

import argparse
from typing import Any


def add_parser(sub: Any) -> None:
    sp = sub.add_parser("schema", help="print the pipeline's JSON Schema")
    sp.set_defaults(handler=handle)


def handle(args: argparse.Namespace) -> int:
    import json

    from tauframe.config.model import json_schema
    from tauframe.extend import manager

    print(json.dumps(json_schema(manager.load_registry()), indent=2))
    return 0
