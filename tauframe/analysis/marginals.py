"""Success rates summed over all but one dimension of a sweep: per world and per value
of each swept key (results.md, "Success by world and by swept value").

Why: a robustness sweep's per-variant table has one row per cell (552 rows for
issue 12's suite), and the questions a user asks of it are marginal ones: which world
fails, does the skid-steer body do worse than the unicycle, does 30 Hz help. Those
were summed by hand from results.csv; here they come with every sweep.
"""

from __future__ import annotations

from typing import Any


def swept_keys(manifest: dict[str, Any]) -> list[str]:
    """The keys a sweep manifest's runs vary (their ``params``), in sweep order."""
    return list(
        dict.fromkeys(k for run in manifest.get("runs", []) for k in run.get("params") or {})
    )


def success(group: list[dict[str, Any]]) -> tuple[int, int]:
    """(successes, runs) of a group of results rows. The denominator is every run,
    as in the per-variant table: a run that failed or is missing counts as not a
    success."""
    wins = sum(r["status"] == "ok" and bool(r.get("success", True)) for r in group)
    return wins, len(group)


def _cell(group: list[dict[str, Any]]) -> str:
    wins, runs = success(group)
    return f"{wins}/{runs} ({100.0 * wins / runs:.1f} %)" if runs else "–"


def values(rows: list[dict[str, Any]], key: str) -> list[str]:
    """The values ``key`` takes, in the order the sweep first ran them."""
    return list(dict.fromkeys(str(r.get(key, "")) for r in rows))


def having(rows: list[dict[str, Any]], key: str, value: str) -> list[dict[str, Any]]:
    return [r for r in rows if str(r.get(key, "")) == value]


def split_key(rows: list[dict[str, Any]], keys: list[str]) -> str | None:
    """The first key with two to four values: the one a per-world row is split by."""
    return next((k for k in keys if 2 <= len(values(rows, k)) <= 4), None)


def marginal_lines(rows: list[dict[str, Any]], keys: list[str]) -> list[str]:
    """results.md's section: one row per world (with a column per value of the first
    key that has two to four values, the robot body in issue 12's suite), then one row
    per value of each key in ``keys`` that takes more than one value. Empty when
    there is nothing to sum over (one world and no swept key)."""
    swept = [k for k in keys if len(values(rows, k)) > 1]
    worlds = [w for w in values(rows, "world") if w]
    if not rows or (len(worlds) < 2 and not swept):
        return []
    lines = ["## Success by world and by swept value", ""]
    if len(worlds) > 1:
        split = split_key(rows, swept)
        columns = values(rows, split) if split else []
        head = ["world", *(f"{split}={v}" for v in columns), "all"]
        lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for w in [*worlds, ""]:
            group = having(rows, "world", w) if w else rows
            cells = [_cell(having(group, split, v)) for v in columns] if split else []
            lines.append(f"| {w or '**all**'} | " + " | ".join([*cells, _cell(group)]) + " |")
        lines.append("")
    if swept:
        lines += ["| key | value | success |", "|---|---|---|"]
        for k in swept:
            lines += [f"| {k} | {v} | {_cell(having(rows, k, v))} |" for v in values(rows, k)]
        lines.append("")
    return lines
