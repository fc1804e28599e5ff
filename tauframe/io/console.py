"""Terminal output shared by the commands: a rich console and the stage table.

Here rather than in the CLI layer because logic modules (the sweep's progress bar,
``tauframe report``'s tables, ``tauframe doctor``) print through it too, and nothing
outside :mod:`tauframe.cli` may import the CLI. rich is imported on first use, so
importing this module costs nothing.
"""

from __future__ import annotations

import sys
from collections.abc import Iterable, Mapping
from typing import Any

#: the columns of ``tauframe plugins`` and of doctor's stage table
STAGE_COLUMNS = ("kind", "name", "distribution", "version", "plugin")


def console(stderr: bool = False) -> Any:
    """A rich console; off a terminal it is wide enough that tables do not wrap names,
    so the output of ``tauframe plugins`` can be read by grep."""
    from rich.console import Console

    stream = sys.stderr if stderr else sys.stdout
    return Console(stderr=stderr, width=None if stream.isatty() else 160)


def stage_rows(registry: Iterable[Any]) -> list[dict[str, str]]:
    """One row per registered stage (a :class:`~tauframe.extend.registry.StageInfo`)."""
    return [{col: str(getattr(s, col)) for col in STAGE_COLUMNS} for s in registry]


def stages_table(rows: Iterable[Mapping[str, str]], title: str) -> Any:
    """The registered stages as a rich table, one row per stage."""
    from rich.table import Table

    table = Table(title=title)
    for col in STAGE_COLUMNS:
        table.add_column(col)
    for row in rows:
        table.add_row(*(row[col] for col in STAGE_COLUMNS))
    return table
