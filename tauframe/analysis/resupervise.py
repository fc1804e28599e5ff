"""``tauframe resupervise RUN``: the supervisor of a recorded run, re-run on the ROI
readings it logged, with a changed config; where its decisions part from the log.

Why: a control change (a classification threshold, a direction rule, a gate) is
usually judged by re-simulating whole sweeps, minutes per run on two cores. Until the
first frame where the new supervisor decides differently, the robot would have seen
exactly what the log holds, so everything up to that frame, and that decision itself,
is exact without rendering a frame. A sweep's runs replayed this way say at once how
many decisions a change touches and, with a world's centre line, whether a changed
committed turn now goes the corner's way (issue 12's direction rules were chosen so).

The measured motion the platform gave the supervisor is in frames.csv (``yaw_rate``,
``odom_heading``) since 2026-12-24, and ``t`` is written exactly: the replay feeds both
back and reproduces the logged decisions frame for frame, on the skid-steer too. Logs
from before have neither: the yaw rate is then taken from the logged heading (``yaw``)
over each frame interval, which for the pybullet unicycle reproduces the logged
decisions; on the skid-steer the replay parts from the log earlier, where a frame time
rounded to 6 decimals falls on the other side of a sense/act boundary (:func:`fidelity`
says where).
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

from tauframe.analysis.failures import START_S, committed_turns, number
from tauframe.errors import DataError, UserError

if TYPE_CHECKING:
    from tauframe.core.types import RoiReading

#: a logged u and a replayed one closer than this are the same command
U_TOLERANCE = 1e-3


@dataclass(frozen=True)
class Decision:
    t: float
    law: str
    env: str
    u: float
    v: float
    phase: str = ""
    rule: str = ""  # a manoeuvre started here: the rule that chose its direction


@dataclass(frozen=True)
class Replay:
    """What :func:`resupervise` found: the replayed decisions, the frame (time) where
    the unchanged supervisor first parts from the log (None: never), the changed
    supervisor's first difference from the unchanged one, and the committed turns of
    each up to there as (t, way, went the corner's way or None)."""

    frames: int
    faithful_until: float | None
    first_change: tuple[Decision, Decision] | None
    turns_before: list[tuple[float, float, bool | None]]
    turns_after: list[tuple[float, float, bool | None]]


def read_run(run_dir: Path) -> tuple[dict[str, Any], list[dict[str, str]], dict[str, Any]]:
    """(config, frames.csv rows, summary) of a run directory, with one-line errors."""
    needed = ("config.yaml", "frames.csv")
    missing = [n for n in needed if not (run_dir / n).is_file()]
    if missing:
        raise UserError(f"{run_dir}: not a run directory (no {', '.join(missing)})")
    config = yaml.safe_load((run_dir / "config.yaml").read_text())
    with (run_dir / "frames.csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    if not rows or "law" not in rows[0] or "t" not in rows[0]:
        raise DataError(f"{run_dir / 'frames.csv'}: no frames with t and law columns")
    summary: dict[str, Any] = {}
    if (run_dir / "summary.json").is_file():
        summary = json.loads((run_dir / "summary.json").read_text())
    return config, rows, summary


def replay(config: dict[str, Any], rows: list[dict[str, str]], source: str) -> list[Decision]:
    """The decisions of a fresh supervisor built from ``config`` on the logged readings."""
    from tauframe.config.model import validate
    from tauframe.core.pipeline import Pipeline
    from tauframe.core.types import Motion
    from tauframe.extend import manager

    registry = manager.load_registry()
    sup = Pipeline(validate(config, registry, source), registry, source).supervisor
    names = [c[4:] for c in rows[0] if c.startswith("tau_") and not c.startswith("tau_true_")]
    out: list[Decision] = []
    prev: tuple[float, float] | None = None
    held = None  # the manoeuvre in force after the last frame
    for row in rows:
        t = float(row["t"])
        yaw = number(row.get("yaw"))
        motion = None
        rate, heading = number(row.get("yaw_rate")), number(row.get("odom_heading"))
        if rate is not None or heading is not None:  # logged as measured: exact
            motion = Motion(yaw_rate=rate, heading=heading)
        elif yaw is not None:
            rate = 0.0
            if prev is not None and t > prev[0]:
                rate = math.remainder(yaw - prev[1], 2.0 * math.pi) / (t - prev[0])
            motion, prev = Motion(yaw_rate=rate), (t, yaw)
        readings = {n: _reading(row, n) for n in names}
        d = sup.step(t, readings, motion)
        c = d.command
        m = getattr(sup, "manoeuvre", None)
        rule = m.rule if m is not None and m is not held else ""
        held = m
        out.append(Decision(t, c.law, d.env, c.u, c.v, c.phase, rule))
    return out


def logged(rows: list[dict[str, str]]) -> list[Decision]:
    return [
        Decision(
            float(r["t"]),
            r["law"],
            r.get("env", ""),
            number(r.get("u")) or 0.0,
            number(r.get("v")) or 0.0,
            r.get("phase", ""),
        )
        for r in rows
    ]


def first_difference(a: Sequence[Decision], b: Sequence[Decision]) -> int | None:
    """The index of the first frame where two decision lists differ (law, class, u)."""
    for k, (x, y) in enumerate(zip(a, b, strict=False)):
        if x.law != y.law or x.env != y.env or abs(x.u - y.u) > U_TOLERANCE:
            return k
    return None


def fidelity(rows: list[dict[str, str]], decisions: Sequence[Decision]) -> float | None:
    """When the replay of the unchanged config first parts from the log (None: never)."""
    k = first_difference(logged(rows), decisions)
    return None if k is None else decisions[k].t


def turns(
    decisions: Sequence[Decision], rows: list[dict[str, str]], platform: dict[str, Any], end: int
) -> list[tuple[float, float, bool | None]]:
    """The committed turns of decisions[:end] (:func:`tauframe.analysis.failures.committed_turns`),
    placed where the log puts the robot at each."""
    as_rows = [
        {"t": str(d.t), "phase": d.phase, "env": d.env, "u": str(d.u), "x": r.get("x", ""),
         "y": r.get("y", ""), "yaw": r.get("yaw", "")}
        for d, r in zip(decisions[:end], rows, strict=False)
    ]  # fmt: skip
    return committed_turns(as_rows, platform)


def resupervise(run_dir: Path, sets: Sequence[str]) -> Replay:
    """Replay ``run_dir``'s supervisor unchanged and with ``sets`` (``--set`` overrides)."""
    config, rows, summary = read_run(run_dir)
    return compare(config, rows, summary, str(run_dir / "config.yaml"), sets)


def compare(
    config: dict[str, Any],
    rows: list[dict[str, str]],
    summary: dict[str, Any],
    source: str,
    sets: Sequence[str],
) -> Replay:
    """:func:`resupervise` on a run already read (:func:`read_run`)."""
    from tauframe.config.overrides import apply_overrides

    base = replay(config, rows, source)
    changed = replay(apply_overrides(config, list(sets), "--set"), rows, source)
    faithful = fidelity(rows, base)
    k = first_difference(base, changed)
    end = len(base) if k is None else k + 1
    platform = summary.get("platform") if isinstance(summary.get("platform"), dict) else {}
    return Replay(
        len(rows),
        faithful,
        None if k is None else (base[k], changed[k]),
        turns(base, rows, platform or {}, end),
        turns(changed, rows, platform or {}, end),
    )


def resupervise_command(runs: Sequence[Path], sets: Sequence[str]) -> int:
    """Print, per run, where the changed supervisor first decides differently and how
    the committed turns up to there compare; a total over the runs at the end."""
    if not sets:
        raise UserError("resupervise: give at least one --set KEY=VALUE to change")
    changed = better = worse = 0
    for run in runs:
        r = resupervise(run, sets)
        line = f"{run}: {r.frames} frames"
        if r.faithful_until is not None:
            line += f"; the unchanged replay parts from the log at t={r.faithful_until:.2f} s"
        if r.first_change is None:
            print(line + "; no decision changes")
            continue
        a, b = r.first_change
        changed += 1
        line += (
            f"; first change at t={a.t:.2f} s: {a.law}/{a.env} u={a.u:+.2f}"
            f" -> {b.law}/{b.env} u={b.u:+.2f}"
        )
        if r.faithful_until is not None and a.t > r.faithful_until:
            line += " (after the replay parted from the log: not exact)"
        last_a = r.turns_before[-1] if r.turns_before else None
        last_b = r.turns_after[-1] if r.turns_after else None
        if (
            last_a
            and last_b
            and last_a[0] == last_b[0] == a.t
            and None not in (last_a[2], last_b[2])
        ):
            verdict = {
                (False, True): "wrong way -> corner's way",
                (True, False): "corner's way -> wrong way",
            }
            key = (bool(last_a[2]), bool(last_b[2]))
            if key in verdict:
                better += key == (False, True)
                worse += key == (True, False)
                line += f"; committed turn: {verdict[key]}"
        print(line)
    print(
        f"{len(runs)} runs: {changed} with a changed decision; committed turns at a corner"
        f" now the corner's way {better}, now the wrong way {worse}"
    )
    return 0


def turn_rules(run_dir: Path) -> list[tuple[str, bool | None]]:
    """(rule, went the corner's way or None) of each committed turn of ``run_dir``
    after the start, up to where the unchanged replay parts from the log (exact:
    until then the replayed supervisor is the recorded one); its rule is the one that
    chose the direction of the manoeuvre in force when the turn began."""
    config, rows, summary = read_run(run_dir)
    base = replay(config, rows, str(run_dir / "config.yaml"))
    k = first_difference(logged(rows), base)
    end = len(base) if k is None else k
    platform = summary.get("platform") if isinstance(summary.get("platform"), dict) else {}
    started = [(d.t, d.rule) for d in base[:end] if d.rule]
    out: list[tuple[str, bool | None]] = []
    for t, _, ok in turns(base, rows, platform or {}, end):
        if t < START_S:
            continue
        rules = [r for ts, r in started if ts <= t]
        out.append((rules[-1] if rules else "(none)", ok))
    return out


def rules_command(runs: Sequence[Path]) -> int:
    """Print, per direction rule, how many committed turns near a corner it chose and
    how many of them went the corner's way, over the exact parts of ``runs``."""
    tally: dict[str, list[int]] = {}
    for run in runs:
        for rule, ok in turn_rules(run):
            row = tally.setdefault(rule, [0, 0, 0])
            row[0 if ok else 1 if ok is False else 2] += 1
    if not tally:
        print(f"{len(runs)} runs: no committed turn in the exact part of any replay")
        return 0
    width = max(len(r) for r in tally)
    print(f"{'rule':<{width}}  corner's way  wrong way  no corner near")
    for rule, (right, wrong, none) in sorted(tally.items(), key=lambda kv: -sum(kv[1][:2])):
        print(f"{rule:<{width}}  {right:>12}  {wrong:>9}  {none:>14}")
    right, wrong = (sum(v[i] for v in tally.values()) for i in (0, 1))
    print(f"{len(runs)} runs: {right + wrong} committed turns near a corner, {wrong} the wrong way")
    return 0


def _reading(row: dict[str, str], name: str) -> RoiReading:
    """A ROI's logged reading, with its plane fit where the log has one."""
    from tauframe.core.types import RoiReading, WallFit

    a, b = number(row.get(f"wall_a_{name}")), number(row.get(f"wall_b_{name}"))
    x = number(row.get(f"wall_x_{name}"))  # absent from logs before it was written
    wall = WallFit(a, b, math.nan if x is None else x) if a is not None and b is not None else None
    count = int(number(row.get(f"n_{name}")) or 0)
    return RoiReading(name, number(row.get(f"tau_{name}")), count, wall)
