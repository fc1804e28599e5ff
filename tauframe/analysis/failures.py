"""Why a run failed, read from its run directory: one kind per failed run, and the
committed turns that went against the world's corner.

A robustness table that says "61 % success" tells a user nothing about what to
change; one that says which behaviour was in force when the robot hit the wall does
(issue 12: "every failure explained"). The kinds follow the supervisor's behaviours,
in the order that attributes a collision to its likely cause rather than to the law
that happened to be in force at the end:

1. ``timeout``, or another non-goal outcome, as the summary says; a timeout is
   ``timeout, driven back the way it came`` when the run ended at least
   ``BACK_M`` short of the farthest it got along the world's centre line (a blind
   rotation that turned it round, then a law that followed a wall back), else
   ``timeout, blind at the end`` when the blind fallback was in force for most of
   its last ``BLIND_END_S`` (stopped, or rotating in place where no tau is measured);
2. ``collision in the first 3 s``: the start pose (off-centre, yawed) left no room;
3. ``collision after a turn stall``: within 5 s of a stretch where the body did not
   answer its turn command (:func:`turn_stalls`: the simulated skid-steer could glide
   straight on with its wheels turning against each other, docs/simulation.md) —
   before the turn's direction, as a body that did not turn says nothing of it;
4. ``collision after a wrong-way turn``: the last committed turn before the
   collision went against the world's next corner — away from the leg after it,
   judged from the heading the turn began at, so that a turn back after an
   overshoot is not wrong (needs the platform's centre line, which the pybullet
   worlds record in summary.json);
5. ``collision within 3 s of the blind fallback``: features were lost just before;
6. ``collision in a committed turn``;
7. ``collision on the <law> law``: the law of the last act phase.

Everything is read, never re-run; a run directory without frames.csv gets the
summary's outcome only.
"""

from __future__ import annotations

import csv
import itertools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

#: a collision this soon after the start is the start pose's
START_S = 3.0
#: a collision this soon after the blind fallback was in force is the fallback's
BLIND_S = 3.0
#: a committed turn is judged against a corner only within this many corridor widths
#: of it (farther, it is an avoidance manoeuvre, not a corner)
NEAR_CORNER_WIDTHS = 1.5
#: when the platform does not say how wide the corridor is
DEFAULT_WIDTH_M = 3.85
#: a turn stall: over STALL_S of the run the commanded turn (the integral of u) is at
#: least STALL_MIN_RAD and the body's heading moved less than STALL_FRACTION of it
STALL_S = 1.5
STALL_MIN_RAD = 0.5
STALL_FRACTION = 0.15
#: a collision this soon after a turn stall ended is the stall's
STALL_RECENT_S = 5.0
#: a timeout this far short of the run's farthest progress went back the way it came
BACK_M = 3.0
#: a timeout blind for most of this many last seconds ended blind
BLIND_END_S = 10.0


@dataclass(frozen=True)
class Attribution:
    """One run: ``kind`` is None for a success; ``turns`` the committed turns judged
    against a corner, ``wrong_way`` how many of them went the other way."""

    kind: str | None
    turns: int = 0
    wrong_way: int = 0
    stalled_s: float | None = 0.0  # time in turn stalls; None: no heading recorded


def attribute(run_dir: Path, summary: dict[str, Any]) -> Attribution:
    """The attribution of one finished run (``summary``: its summary.json)."""
    rows = _frames(run_dir / "frames.csv")
    platform = summary.get("platform") if isinstance(summary.get("platform"), dict) else {}
    judged = judge_turns(rows, platform or {})
    turns, wrong = len(judged), sum(not ok for _, ok in judged)
    found = turn_stalls(rows)
    stalls = found or []
    stalled = None if found is None else round(sum(b - a for a, b in stalls), 2)
    if summary.get("success", True) and summary.get("outcome") in (None, "goal"):
        return Attribution(None, turns, wrong, stalled)
    outcome = summary.get("outcome")
    if outcome == "timeout":
        return Attribution(timeout_kind(rows, platform or {}), turns, wrong, stalled)
    if outcome != "collision":
        return Attribution(str(outcome or "failed"), turns, wrong, stalled)
    return Attribution(collision_kind(rows, judged, stalls), turns, wrong, stalled)


def collision_kind(
    rows: list[dict[str, str]],
    judged: list[tuple[float, bool]],
    stalls: list[tuple[float, float]] | None = None,
) -> str:
    """The kind of a collision at the end of ``rows`` (see the module's docstring)."""
    if not rows:
        return "collision"
    t_end = number(rows[-1].get("t")) or 0.0
    if t_end < START_S:
        return f"collision in the first {START_S:g} s"
    if stalls and stalls[-1][1] >= t_end - STALL_RECENT_S:
        return "collision after a turn stall"
    if judged and not judged[-1][1]:
        return "collision after a wrong-way turn"
    recent = [r for r in rows if (number(r.get("t")) or 0.0) >= t_end - BLIND_S]
    if any(r.get("law") == "blind" for r in recent):
        return f"collision within {BLIND_S:g} s of the blind fallback"
    acting = [r for r in rows if r.get("phase") in ("act", "continuous")]
    if acting and acting[-1].get("env") == "turn":
        return "collision in a committed turn"
    law = acting[-1].get("law") if acting else None
    return f"collision on the {law} law" if law else "collision"


def timeout_kind(rows: list[dict[str, str]], platform: dict[str, Any]) -> str:
    """The kind of a timeout (see the module's docstring). Why two kinds: a timeout
    says only that the goal was not reached in time; whether the robot turned round
    and drove back, or stood blind, says which behaviour to look at."""
    line = platform.get("centreline")
    pts = [(float(p[0]), float(p[1])) for p in line] if isinstance(line, list) else []
    xy = ((number(r.get("x")), number(r.get("y"))) for r in rows) if len(pts) >= 2 else ()
    progress = [along(pts, x, y) for x, y in xy if x is not None and y is not None]
    if progress and max(progress) - progress[-1] >= BACK_M:
        return "timeout, driven back the way it came"
    t_end = number(rows[-1].get("t")) if rows else None
    if t_end is not None:
        last = [r for r in rows if (number(r.get("t")) or 0.0) >= t_end - BLIND_END_S]
        if 2 * sum(r.get("law") == "blind" for r in last) > len(last):
            return "timeout, blind at the end"
    return "timeout"


def along(pts: list[tuple[float, float]], x: float, y: float) -> float:
    """How far along the polyline ``pts`` the point nearest to (x, y) is, in metres."""
    best, start, out = math.inf, 0.0, 0.0
    for (ax, ay), (bx, by) in itertools.pairwise(pts):
        dx, dy = bx - ax, by - ay
        seg = math.hypot(dx, dy)
        f = 0.0 if seg == 0.0 else max(0.0, min(1.0, ((x - ax) * dx + (y - ay) * dy) / seg**2))
        d = math.hypot(ax + f * dx - x, ay + f * dy - y)
        if d < best:
            best, out = d, start + f * seg
        start += seg
    return out


def judge_turns(rows: list[dict[str, str]], platform: dict[str, Any]) -> list[tuple[float, bool]]:
    """(time, went the corner's way) of each committed turn that starts near one of the
    centre line's corners, after the start (:func:`committed_turns`)."""
    return [
        (t, ok) for t, _, ok in committed_turns(rows, platform) if ok is not None and t >= START_S
    ]


def committed_turns(
    rows: list[dict[str, str]], platform: dict[str, Any]
) -> list[tuple[float, float, bool | None]]:
    """(time, way, went the corner's way) of each committed turn: the first act (or
    continuous) row turning (u != 0) of a run of rows classed "turn", its way the
    sign of u (+ left); None where no corner of the centre line is near, or there is
    none. Where the row has the robot's heading (``yaw``), the corner's way is the
    turn towards the leg after the nearest corner from that heading
    (:func:`way_from`): a robot that overshot turns back, and that is right; None
    when it already heads along that leg."""
    line = platform.get("centreline")
    pts = [(float(p[0]), float(p[1])) for p in line] if isinstance(line, list) else []
    reach = NEAR_CORNER_WIDTHS * (number(platform.get("width_m")) or DEFAULT_WIDTH_M)
    out: list[tuple[float, float, bool | None]] = []
    counted = False  # this run of "turn" rows has given its turn
    for row in rows:
        if row.get("phase") not in ("act", "continuous"):
            continue
        env = row.get("env")
        t, u = number(row.get("t")), number(row.get("u"))
        x, y = number(row.get("x")), number(row.get("y"))
        if env != "turn":
            counted = False
            continue
        if counted or t is None or not u:
            continue  # u = 0: approaching the corner (commit.approach_m), not turning yet
        counted = True
        way = None
        if len(pts) >= 3 and x is not None and y is not None:
            way = way_from(pts, x, y, reach, number(row.get("yaw")))
        out.append((t, math.copysign(1.0, u), None if way in (None, 0.0) else way * u > 0))
    return out


#: a heading within this of the leg after the corner is along it: no way to judge
ALIGNED_RAD = 0.2


def way_from(
    pts: list[tuple[float, float]], x: float, y: float, within: float, heading: float | None
) -> float | None:
    """+1 / -1: the way to turn at (x, y) for the leg after the nearest interior vertex
    within ``within`` metres; 0.0 when ``heading`` is within ``ALIGNED_RAD`` of that
    leg; None when no vertex is near. Without a heading, the corner's own way
    (:func:`corner_way`). Why the heading: at an overshot corner (a 90 degree L turned
    2.3 rad) the turn back towards the new leg is the right one, and was counted wrong
    (seed 0 of the quick form, seven corner worlds: 40 of 79 "wrong-way" turns)."""
    corner = corner_way(pts, x, y, within)
    k = nearest_vertex(pts, x, y, within)
    if corner is None or heading is None or k is None:
        return corner
    leg = math.atan2(pts[k + 1][1] - pts[k][1], pts[k + 1][0] - pts[k][0])
    diff = math.remainder(leg - heading, math.tau)
    return 0.0 if abs(diff) < ALIGNED_RAD else math.copysign(1.0, diff)


def turn_stalls(rows: list[dict[str, str]]) -> list[tuple[float, float]] | None:
    """(start, end) of each stretch in which the body did not answer its turn command:
    every ``STALL_S`` window in it commanded at least ``STALL_MIN_RAD`` of turn (u
    integrated over the frames, in place or driving) and the heading (``yaw``, the
    platform's truth) moved less than ``STALL_FRACTION`` of that, or the other way.

    Why: a failure that is the body's, not the method's, must say so. The simulated
    skid-steer, entering a committed turn at speed, can glide straight on for seconds
    at u = 1 (a gaze ablation run, S, seed 15: 0.04 rad in 3.3 s), and such runs failed
    far more often than the others (docs/simulation.md). None for a run without a yaw
    (a replay of recorded data) or without frames: not known, not stall-free."""
    if not rows:
        return None
    t: list[float] = []
    u: list[float] = []
    yaw: list[float] = []
    for row in rows:
        tt, uu, yy = number(row.get("t")), number(row.get("u")), number(row.get("yaw"))
        if tt is None or uu is None or yy is None:
            return None
        t.append(tt)
        u.append(uu)
        yaw.append(yy)
    out: list[tuple[float, float]] = []
    lo = 0
    asked = moved = 0.0  # over frames lo .. hi - 1, each to the next
    for hi in range(1, len(t)):
        asked += u[hi - 1] * (t[hi] - t[hi - 1])
        moved += math.remainder(yaw[hi] - yaw[hi - 1], math.tau)
        while t[hi] - t[lo] > STALL_S + 1e-9:
            asked -= u[lo] * (t[lo + 1] - t[lo])
            moved -= math.remainder(yaw[lo + 1] - yaw[lo], math.tau)
            lo += 1
        # not a whole window yet (at 15 Hz a window is 22 intervals, 1.4667 s: exactly
        # half a frame short, so the comparison needs a margin against rounding)
        if t[hi] - t[lo] < STALL_S - 0.5 * (t[hi] - t[hi - 1]) - 1e-6:
            continue
        toward = moved if asked > 0 else -moved  # the heading change the way asked
        if abs(asked) >= STALL_MIN_RAD and toward < STALL_FRACTION * abs(asked):
            first = next((k for k in range(lo, hi) if u[k] * asked > 0.0), lo)
            start = t[first]  # from the first frame that asked for this turn
            if out and start <= out[-1][1]:
                start = out.pop()[0]
            out.append((start, t[hi]))
    return out


def nearest_vertex(pts: list[tuple[float, float]], x: float, y: float, within: float) -> int | None:
    """The index of the centre line's interior vertex nearest to (x, y), if it is within
    ``within`` metres; else None."""
    best: tuple[float, int] | None = None
    for k in range(1, len(pts) - 1):
        d = math.hypot(pts[k][0] - x, pts[k][1] - y)
        if best is None or d < best[0]:
            best = (d, k)
    return None if best is None or best[0] > within else best[1]


def corner_way(pts: list[tuple[float, float]], x: float, y: float, within: float) -> float | None:
    """+1 (left) or -1 (right): the way the centre line turns at its interior vertex
    nearest to (x, y), if that vertex is within ``within`` metres; else None."""
    k = nearest_vertex(pts, x, y, within)
    if k is None:
        return None
    (ax, ay), (bx, by), (cx, cy) = pts[k - 1], pts[k], pts[k + 1]
    cross = (bx - ax) * (cy - by) - (by - ay) * (cx - bx)
    return None if cross == 0.0 else math.copysign(1.0, cross)


def failure_table(rows: list[dict[str, Any]]) -> tuple[list[str], list[list[str]]]:
    """results.md's "Failures by kind": one row per kind (most frequent first), a
    column per world (when the sweep has worlds) and the total."""
    failed = [r for r in rows if r.get("failure")]
    worlds = sorted({str(r.get("world") or "") for r in rows} - {""})
    kinds: dict[str, int] = {}
    for r in failed:
        kinds[r["failure"]] = kinds.get(r["failure"], 0) + 1
    head = ["failure", *worlds, "all"]
    cells = []
    for kind in sorted(kinds, key=lambda k: (-kinds[k], k)):
        per = [sum(r["failure"] == kind and r.get("world") == w for r in failed) for w in worlds]
        cells.append([kind, *(str(n) if n else "" for n in per), str(kinds[kind])])
    return head, cells


def stall_line(rows: list[dict[str, Any]]) -> str | None:
    """results.md's line on turn stalls (:func:`turn_stalls`), when a run had one: how
    many runs, and how often they failed against the runs without one."""
    known = [r for r in rows if r.get("stalled_s") not in (None, "")]
    stalled = [r for r in known if (number(r.get("stalled_s")) or 0.0) > 0.0]
    if not stalled:
        return None
    others = [r for r in known if not (number(r.get("stalled_s")) or 0.0) > 0.0]

    def failed(group: list[dict[str, Any]]) -> str:
        n = sum(bool(r.get("failure")) for r in group)
        return f"{n} of {len(group)} failed" if group else "none"

    return (
        f"Runs with a turn stall (the body did not answer its turn command for"
        f" {STALL_S:g} s or more): {len(stalled)} of {len(known)}; {failed(stalled)}"
        f" (without one: {failed(others)})."
    )


def _frames(path: Path) -> list[dict[str, str]]:
    if not path.is_file():
        return []
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


def number(value: Any) -> float | None:
    """A CSV/JSON field as a finite float, else None (empty, text, inf, nan)."""
    try:
        out = float(value)
    except (TypeError, ValueError):
        return None
    return out if math.isfinite(out) else None
