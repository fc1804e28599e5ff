"""``commit.approach_m`` on rendered frames: configs/navigate.yaml at a 3.0 m T,
whose wall ahead every ROI sees 4 m before it (the flat cue) while the branch's
opening begins 3 m before it. Turned at once, the turn began before the opening;
approached, it begins inside the junction and the robot goes down the branch."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import pytest

from tauframe.analysis.failures import committed_turns
from tauframe.cli import main

pytestmark = [pytest.mark.sim, pytest.mark.slow]
ROOT = Path(__file__).resolve().parents[3]
T_RIGHT = [
    "platform.world.kind=T",
    "platform.world.turn=right",
    "supervisor.commit.prefer=right",
    "platform.world.width_m=3.0",
    "platform.seed=11",
    "platform.max_time_s=30",
]


def first_turn(tmp_path: Path, name: str, sets: list[str]) -> tuple[float, dict[str, object]]:
    """(metres before the junction's centre where the first committed turn began, summary)."""
    out = tmp_path / name
    argv = ["run", str(ROOT / "configs" / "navigate.yaml"), "--out", str(out), "--quiet"]
    argv += [a for s in T_RIGHT + sets for a in ("--set", s)] + ["--no-plots"]
    assert main(argv) == 0
    summary = json.loads((out / "summary.json").read_text())
    rows = list(csv.DictReader((out / "frames.csv").open()))
    turns = committed_turns(rows, summary["platform"])
    assert turns, "no committed turn"
    t0 = turns[0][0]
    row = next(r for r in rows if float(r["t"]) >= t0)
    centre_x = float(summary["platform"]["centreline"][1][0])  # the junction's centre
    assert math.isfinite(float(row["x"]))
    return centre_x - float(row["x"]), summary


def test_sim_approach_turns_inside_the_junction(tmp_path: Path) -> None:
    early, _ = first_turn(tmp_path, "at_once", ["supervisor.commit.approach_m=null"])
    late, summary = first_turn(tmp_path, "approach", [])  # navigate.yaml's approach_m
    width = 3.0
    assert late <= 0.6 * width  # inside the opening, which begins 0.5 widths before
    assert early >= late + 0.5
    assert summary["outcome"] == "goal"
