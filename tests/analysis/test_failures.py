"""Failure attribution (analysis.failures): one kind per failed run, and committed
turns judged against the world's corner, from the run directory alone."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest

from tauframe.analysis.failures import (
    attribute,
    collision_kind,
    committed_turns,
    corner_way,
    judge_turns,
    timeout_kind,
    turn_stalls,
    way_from,
)
from tauframe.analysis.report import write_results

HEADER = "frame,t,phase,env,law,v,u,x,y,yaw"
#: an L turning left at (8, 0), 3 m wide
L_LEFT = {"centreline": [[0.0, 0.0], [8.0, 0.0], [8.0, 7.0]], "width_m": 3.0}


def frames(
    folder: Path,
    end_s: float,
    turn_at: float | None,
    turn_u: float,
    last_law: str = "corner",
    answer: float = 1.0,
) -> None:
    """Sense/act cycles of 0.4 / 0.2 s at 1 m/s along y = 0; from ``turn_at`` the act
    phases are a committed turn with ``turn_u``, the last second runs ``last_law``.
    The heading turns by ``answer`` of what was commanded (0: a body that glides on)."""
    folder.mkdir(parents=True, exist_ok=True)
    rows, k, t, yaw = [HEADER], 0, 0.0, 0.0
    while t <= end_s + 1e-9:
        act = (t % 0.6) >= 0.4 - 1e-9
        turning = turn_at is not None and t >= turn_at
        env = "turn" if turning and act else "corridor"
        law = last_law if t >= end_s - 1.0 else ("corner" if turning else "balance")
        u = turn_u if turning and act else 0.0
        phase = "act" if act else "sense"
        rows.append(f"{k},{t:.3f},{phase},{env},{law},1.0,{u},{min(t, 8.0):.3f},0.0,{yaw:.4f}")
        k, t, yaw = k + 1, t + 0.1, yaw + answer * u * 0.1
    (folder / "frames.csv").write_text("\n".join(rows) + "\n")


def summary(outcome: str, platform: dict[str, Any] | None = None) -> dict[str, Any]:
    return {"outcome": outcome, "success": outcome == "goal", "platform": platform or L_LEFT}


def test_corner_way_is_the_turn_of_the_nearest_interior_vertex() -> None:
    pts = [(0.0, 0.0), (8.0, 0.0), (8.0, 7.0), (16.0, 7.0)]  # an S: left, then right
    assert corner_way(pts, 7.0, 0.0, 4.5) == 1.0
    assert corner_way(pts, 8.0, 6.0, 4.5) == -1.0
    assert corner_way(pts, 2.0, 0.0, 4.5) is None  # no corner within reach


def test_attribute_a_turn_against_the_corner_is_the_collision_cause(tmp_path: Path) -> None:
    frames(tmp_path, end_s=9.0, turn_at=7.0, turn_u=-1.0, last_law="blind")
    why = attribute(tmp_path, summary("collision"))
    assert (why.kind, why.turns, why.wrong_way) == ("collision after a wrong-way turn", 1, 1)


def test_attribute_blind_fallback_before_a_collision(tmp_path: Path) -> None:
    frames(tmp_path, end_s=9.0, turn_at=7.0, turn_u=1.0, last_law="blind")
    why = attribute(tmp_path, summary("collision"))
    assert (why.kind, why.turns, why.wrong_way) == (
        "collision within 3 s of the blind fallback",
        1,
        0,
    )


def test_attribute_a_body_that_did_not_answer_its_turn_is_a_turn_stall(tmp_path: Path) -> None:
    frames(tmp_path, end_s=12.0, turn_at=7.0, turn_u=1.5, answer=0.1)  # 10 %: a glide
    why = attribute(tmp_path, summary("collision"))
    assert why.kind == "collision after a turn stall"
    # from the first act phase of the turn (7.0 s) to the end: 2.5 rad asked, 0.25 turned
    assert why.stalled_s == pytest.approx(4.9, abs=0.05), why.stalled_s
    frames(tmp_path, end_s=12.0, turn_at=7.0, turn_u=1.5, answer=0.3)  # a slow body
    slow = attribute(tmp_path, summary("collision"))
    assert (slow.kind, slow.stalled_s) == ("collision in a committed turn", 0.0)


def test_turn_stalls_need_a_whole_window_of_asked_turn() -> None:
    def rows(us: list[float], answer: float) -> list[dict[str, str]]:
        out, yaw = [], 0.0
        for k, u in enumerate(us):
            out.append({"t": f"{k / 15:.4f}", "u": str(u), "yaw": f"{yaw:.5f}"})
            yaw = math.remainder(yaw + answer * u / 15, math.tau)
        return out

    assert turn_stalls(rows([1.0] * 20, 0.0)) == []  # 1.27 s: shorter than a window
    (stall,) = turn_stalls(rows([0.0] * 10 + [1.0] * 40, 0.05))
    assert stall[0] == pytest.approx(10 / 15, abs=1e-3)  # the first frame asking to turn
    assert stall[1] == pytest.approx(49 / 15, abs=1e-3)
    assert turn_stalls(rows([-1.0] * 40, 0.5)) == []  # half the asked turn: a lagging body
    assert turn_stalls(rows([0.3] * 40, 0.0)) == []  # 0.45 rad asked per window: too little
    assert turn_stalls(rows([1.0] * 60, -0.5)) != []  # turning the other way is no answer
    assert turn_stalls(rows([1.0] * 60, 1.0)) == []  # across +-pi: still the asked turn
    no_yaw = [{"t": f"{k / 15:.4f}", "u": "1", "yaw": ""} for k in range(40)]
    assert turn_stalls(no_yaw) is None  # no heading recorded: not known, not stall-free
    assert turn_stalls([]) is None
    # at 15 Hz a window is 22 intervals (1.4667 s): one window long is a stall too
    (short,) = turn_stalls(rows([1.0] * 23, 0.0))
    assert short == (0.0, pytest.approx(22 / 15, abs=1e-3))


@pytest.mark.parametrize(
    ("end_s", "turn_at", "last_law", "outcome", "kind"),
    [
        (2.0, None, "balance", "collision", "collision in the first 3 s"),
        (9.0, None, "wall_left", "collision", "collision on the wall_left law"),
        (9.0, 7.0, "corner", "collision", "collision in a committed turn"),
        (9.0, None, "balance", "timeout", "timeout"),  # x = 8 at the end: no way back
        (9.0, 7.0, "corner", "goal", None),
    ],
)
def test_attribute_kinds(
    tmp_path: Path,
    end_s: float,
    turn_at: float | None,
    last_law: str,
    outcome: str,
    kind: str | None,
) -> None:
    frames(tmp_path, end_s, turn_at, 1.0, last_law)
    assert attribute(tmp_path, summary(outcome)).kind == kind


def test_judge_turns_skips_the_start_and_turns_far_from_a_corner(tmp_path: Path) -> None:
    import csv

    frames(tmp_path, end_s=9.0, turn_at=1.0, turn_u=-1.0)  # turns from x = 1 m on
    rows = list(csv.DictReader((tmp_path / "frames.csv").open()))
    assert judge_turns(rows, L_LEFT) == []  # at 1.4 m: the start, and 6.6 m from the corner
    assert judge_turns(rows, {"walls": []}) == []  # no centre line: nothing judged
    assert collision_kind([], []) == "collision"


def test_write_results_tables_the_failures_by_world(tmp_path: Path) -> None:
    runs = []
    cases = [("L", 1.0, "goal"), ("L", -1.0, "collision"), ("U", -1.0, "collision")]
    for i, (world, u, outcome) in enumerate(cases):
        name = f"v/{world}/seed{i}"
        # the third body glides on through its turn: a stall, after the wrong-way turn
        frames(tmp_path / "runs" / name, 9.0, 7.0, u, "blind", answer=0.0 if i == 2 else 1.0)
        (tmp_path / "runs" / name / "summary.json").write_text(json.dumps(summary(outcome)))
        runs.append({"name": name, "variant": "v", "world": world, "seed": i, "params": {}})
    (tmp_path / "sweep.json").write_text(json.dumps({"sweep": "s.yaml", "runs": runs}))
    rows = write_results(tmp_path)
    # a body that did not turn says nothing of the turn's direction: the stall first
    assert [r["failure"] for r in rows] == [
        "",
        "collision after a wrong-way turn",
        "collision after a turn stall",
    ]
    md = (tmp_path / "results.md").read_text()
    assert "| failure | L | U | all |" in md
    assert "| collision after a wrong-way turn | 1 |  | 1 |" in md
    assert "| collision after a turn stall |  | 1 | 1 |" in md
    assert "Committed turns near a corner: 3; against the corner's way: 2 (66.7 %)." in md
    assert [r["stalled_s"] for r in rows] == [0.0, 0.0, pytest.approx(1.9, abs=0.05)]
    assert "with a turn stall (the body did not answer its turn command for 1.5 s or more):" in md
    assert "1 of 3; 1 of 1 failed (without one: 1 of 2 failed)." in md


def test_timeout_kind_back_the_way_it_came_blind_or_plain() -> None:
    """A single wall's line (0, 0) -> (24, 0): out to x = 18 and back to 6 is driven
    back; standing blind for the last 10 s is blind at the end; neither: a timeout."""
    line = {"centreline": [[-2.0, 0.0], [24.0, 0.0]]}

    def rows(xs: list[float], laws: list[str]) -> list[dict[str, str]]:
        return [
            {"t": f"{k * 0.5:.2f}", "x": f"{x:.2f}", "y": "0.3", "law": law}
            for k, (x, law) in enumerate(zip(xs, laws, strict=True))
        ]

    out_and_back = [min(k, 36) * 0.5 - max(k - 36, 0) * 0.5 for k in range(60)]  # 18 -> 6
    assert timeout_kind(rows(out_and_back, ["wall_left"] * 60), line) == (
        "timeout, driven back the way it came"
    )
    assert timeout_kind(rows(out_and_back[:40], ["wall_left"] * 40), line) == "timeout"  # 2 m
    stood = [min(k, 20) * 0.5 for k in range(60)]  # 10 m, then 20 s standing
    laws = ["wall_left"] * 35 + ["blind"] * 25  # blind for the last 12.5 s
    assert timeout_kind(rows(stood, laws), line) == "timeout, blind at the end"
    assert timeout_kind(rows(stood, ["wall_left"] * 50 + ["blind"] * 10), line) == "timeout"
    assert timeout_kind(rows(out_and_back, ["blind"] * 60), {}) == "timeout, blind at the end"
    # an L: along its second leg is progress, not a way back
    ell = {"centreline": [[0.0, 0.0], [8.0, 0.0], [8.0, 7.0]]}
    first = [{"t": str(k), "x": f"{k:.1f}", "y": "0.0", "law": "balance"} for k in range(8)]
    up = [{"t": str(8 + k), "x": "8.0", "y": f"{k * 0.5:.1f}", "law": "balance"} for k in range(12)]
    assert timeout_kind(first + up, ell) == "timeout"  # 8 m, then 5.5 m up the second leg
    down = [{**r, "t": str(20 + k)} for k, r in enumerate(up[::-1])]  # and back down it
    assert timeout_kind(first + up + down, ell) == "timeout, driven back the way it came"


def test_a_turn_back_after_an_overshot_corner_is_the_corners_way() -> None:
    pts = [(0.0, 0.0), (8.0, 0.0), (8.0, 7.0)]  # L_LEFT: the new leg heads +y (pi / 2)
    assert way_from(pts, 7.0, 0.0, 4.5, 0.0) == 1.0  # coming along the first leg: left
    assert way_from(pts, 7.0, 0.0, 4.5, None) == 1.0  # no heading: the corner's way
    assert way_from(pts, 8.0, 1.0, 4.5, 2.3) == -1.0  # turned 2.3 rad: back to the right
    assert way_from(pts, 8.0, 1.0, 4.5, math.pi / 2 + 0.1) == 0.0  # along the new leg
    assert way_from(pts, 2.0, 0.0, 4.5, 0.0) is None  # no corner within reach

    def turn(u: float, yaw: float) -> list[dict[str, str]]:
        row = {"t": "5.0", "phase": "act", "env": "turn", "u": str(u), "x": "8.0", "y": "1.0"}
        return [{**row, "yaw": str(yaw)}]

    assert committed_turns(turn(-1.0, 2.3), L_LEFT) == [(5.0, -1.0, True)]
    assert committed_turns(turn(1.0, 2.3), L_LEFT) == [(5.0, 1.0, False)]
    assert committed_turns(turn(1.0, math.pi / 2), L_LEFT) == [(5.0, 1.0, None)]
    no_yaw = turn(-1.0, 2.3)
    no_yaw[0]["yaw"] = ""
    assert committed_turns(no_yaw, L_LEFT) == [(5.0, -1.0, False)]  # the corner's way only
