"""configs/navigate_gaze.yaml on rendered frames: navigate.yaml's supervisor with spread
steering, the camera stabilised through each sense window and recentred in each act
phase. The body turns while sensing, yet the sensed frames' tau stays close to the
truth, because the camera does not turn with it; the same turn sensed by a rigid
camera, with no derotation, is not."""

from __future__ import annotations

import csv
import itertools
import json
import statistics
from pathlib import Path

import pytest

from tauframe.cli import main

pytestmark = [pytest.mark.sim, pytest.mark.slow]
ROOT = Path(__file__).resolve().parents[3]
L_WORLD = ["platform.world.kind=L", "platform.seed=3", "platform.max_time_s=30"]


def _run(
    tmp_path: Path, name: str, sets: list[str]
) -> tuple[dict[str, object], list[dict[str, str]]]:
    out = tmp_path / name
    argv = ["run", str(ROOT / "configs" / "navigate_gaze.yaml"), "--out", str(out), "--quiet"]
    argv += [a for s in L_WORLD + sets for a in ("--set", s)] + ["--no-plots"]
    assert main(argv) == 0
    rows = list(csv.DictReader((out / "frames.csv").open()))
    return json.loads((out / "summary.json").read_text()), rows


def _sensed_turning_error(rows: list[dict[str, str]], roi: str) -> float:
    """Median |tau / tau_true - 1| of ``roi`` over sense frames whose flow came from
    a turn (the previous frame's u != 0) within the window (the frame after an act
    frame saw the recentring and is left out of the window)."""
    errors = []
    for prev, row in itertools.pairwise(rows):
        per, true = row[f"tau_{roi}"], row[f"tau_true_{roi}"]
        within = row["phase"] == prev["phase"] == "sense"
        turned = abs(float(prev["u"])) > 1e-9
        if within and turned and per and true and float(true) > 0:
            errors.append(abs(float(per) / float(true) - 1.0))
    assert len(errors) > 20
    return statistics.median(errors)


def test_sim_spread_turns_while_sensing_with_the_camera_stabilised(tmp_path: Path) -> None:
    summary, rows = _run(tmp_path, "active", [])
    assert summary["outcome"] == "goal"
    sense = [r for r in rows if r["phase"] == "sense"]
    turning = [r for r in sense if abs(float(r["u"])) > 0.05]
    assert len(turning) > 0.2 * len(sense)  # the body steers through sense windows
    # stabilised through a window, back to the body's heading in the act phase
    assert max(abs(float(r["pan"])) for r in sense) > 0.05
    acts = [r for r in rows if r["phase"] == "act" and r["gaze"] == "turn"]
    assert acts and max(abs(float(r["pan"])) for r in acts) < 0.03
    # measured: fl 0.017, fr 0.015; l 0.035, r 0.044 (nearer the FOE, so noisier)
    assert _sensed_turning_error(rows, "fl") < 0.05
    assert _sensed_turning_error(rows, "fr") < 0.05
    assert _sensed_turning_error(rows, "l") < 0.1 and _sensed_turning_error(rows, "r") < 0.1


def test_sim_spread_with_a_rigid_camera_reads_the_rotation(tmp_path: Path) -> None:
    rigid = [
        "gaze.enabled=false",
        "platform.camera.pan.enabled=false",
        "tau.centre=principal_point",
        "tau.derotate=false",
    ]
    _, rows = _run(tmp_path, "rigid", rigid)
    # measured 0.88 (the rigid robot does not make the corner: too few fr frames)
    assert _sensed_turning_error(rows, "fl") > 0.4
