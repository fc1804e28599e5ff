"""``tauframe resupervise``: a recorded run's supervisor replayed on its logged
readings reproduces the logged decisions, and a changed config's first different
decision is found and judged against the world's corner."""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path

import pytest
import yaml

from tauframe.analysis.resupervise import resupervise, turn_rules
from tauframe.cli import main

ROOT = Path(__file__).resolve().parents[2]
SWAPPED = ["supervisor.classify.left=[r, fr]", "supervisor.classify.right=[l, fl]"]


@pytest.fixture(scope="module")
def l_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """configs/navigate.yaml in a left L, 14 s: a straight part and the corner's turn."""
    out = tmp_path_factory.mktemp("resup") / "run"
    sets = ["platform.world.kind=L", "platform.max_time_s=14", "platform.seed=3"]
    argv = ["run", str(ROOT / "configs" / "navigate.yaml"), "--out", str(out), "--quiet"]
    argv += [a for s in sets for a in ("--set", s)] + ["--no-plots"]
    assert main(argv) == 0
    return out


@pytest.fixture(scope="module")
def l_run_unfitted(l_run: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The same run as logged before readings carried plane fits (no wall_* columns).
    Swapping the classifier's side lists mirrors its choices only there: the fits
    carry the walls' true sides, which no list swaps."""
    out = tmp_path_factory.mktemp("unfitted") / "run"
    shutil.copytree(l_run, out)
    with (l_run / "frames.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    keep = [c for c in rows[0] if not c.startswith("wall_")]
    assert len(keep) < len(rows[0])  # the fits were logged
    with (out / "frames.csv").open("w", newline="") as fh:
        writer = csv.DictWriter(fh, keep, extrasaction="ignore", lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
    return out


@pytest.mark.sim
@pytest.mark.slow
def test_resupervise_unchanged_reproduces_the_log_and_finds_a_changed_turn(
    l_run: Path, l_run_unfitted: Path
) -> None:
    same = resupervise(l_run, ["supervisor.classify.turn_tau_s=4.0"])  # navigate.yaml's value
    assert same.faithful_until is None  # the unicycle's decisions, frame for frame
    assert same.first_change is None
    assert same.turns_before and all(ok for _, _, ok in same.turns_before)

    # the classifier's sides swapped: its direction choices mirror, the first
    # committed turn goes the other way
    flipped = resupervise(l_run_unfitted, SWAPPED)
    assert flipped.first_change is not None
    before, after = flipped.first_change
    assert before.t == after.t and before.u * after.u < 0
    assert flipped.turns_before[-1][2] is True and flipped.turns_after[-1][2] is False


@pytest.mark.sim
@pytest.mark.slow
def test_resupervise_command_reports_and_rejects(
    l_run: Path, l_run_unfitted: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["resupervise", str(l_run_unfitted), "--set", SWAPPED[0], "--set", SWAPPED[1]]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "committed turn: corner's way -> wrong way" in out
    assert "1 runs: 1 with a changed decision" in out
    assert main(["resupervise", str(l_run)]) == 2  # nothing to change
    assert "give at least one --set" in capsys.readouterr().err
    assert main(["resupervise", str(tmp_path), "--set", "seed=1"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.endswith("not a run directory (no config.yaml, frames.csv)") and "\n" not in err
    summary = json.loads((l_run / "summary.json").read_text())
    assert summary["platform"]["centreline"]  # what the corner judgement reads


@pytest.mark.sim
@pytest.mark.slow
def test_resupervise_rules_tallies_each_committed_turn_by_its_rule(
    l_run: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    found = turn_rules(l_run)
    # the L's corner: at least one committed turn judged against it, each with the
    # name of the rule that chose its direction, and the corner's way
    judged = [(rule, ok) for rule, ok in found if ok is not None]
    assert judged and all(ok for _, ok in judged)
    assert all(rule and rule != "(none)" for rule, _ in found)
    assert main(["resupervise", "--rules", str(l_run), str(l_run)]) == 0
    out = capsys.readouterr().out
    first = judged[0][0]
    row = next(line for line in out.splitlines() if line.startswith(first + " "))
    assert int(row.split()[1]) == 2 * sum(r == first for r, _ in judged)  # counted twice
    assert f"2 runs: {2 * len(judged)} committed turns near a corner, 0 the wrong way" in out
    assert main(["resupervise", "--rules", str(l_run), "--set", "seed=1"]) == 2
    assert "--rules replays the recorded config" in capsys.readouterr().err


@pytest.mark.sim
@pytest.mark.slow
def test_resupervise_replays_the_skid_steer_frame_for_frame(tmp_path: Path) -> None:
    """The skid-steer's measured yaw rate is logged (``yaw_rate``) and its frame times
    exactly, so its replay is exact too; without them it parts from the log."""
    out = tmp_path / "run"
    sets = ["platform.world.kind=L", "platform.robot.model=skid_steer", "platform.camera.fps=30"]
    sets += ["platform.max_time_s=12", "platform.seed=1"]
    argv = ["run", str(ROOT / "configs" / "navigate.yaml"), "--out", str(out), "--quiet"]
    assert main(argv + [a for s in sets for a in ("--set", s)] + ["--no-plots"]) == 0
    with (out / "frames.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert all(r["yaw_rate"] for r in rows[1:])
    assert resupervise(out, ["supervisor.classify.turn_tau_s=4.0"]).faithful_until is None
    # the same log as older code wrote it: no yaw_rate, times to 6 decimals
    old = tmp_path / "old"
    shutil.copytree(out, old)
    keep = [c for c in rows[0] if c != "yaw_rate"]
    with (old / "frames.csv").open("w", newline="") as fh:
        writer = csv.DictWriter(fh, keep, extrasaction="ignore", lineterminator="\n")
        writer.writeheader()
        writer.writerows({**r, "t": f"{float(r['t']):.6f}"} for r in rows)
    assert resupervise(old, ["supervisor.classify.turn_tau_s=4.0"]).faithful_until is not None


@pytest.mark.sim
@pytest.mark.slow
def test_resupervise_rerun_simulates_only_the_runs_a_change_alters(
    l_run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # navigate.yaml's own value: the replay is exact and nothing changes, so the run
    # stands as recorded and nothing is simulated
    same = ["resupervise", str(l_run), "--set", "supervisor.classify.turn_tau_s=4.0"]
    assert main([*same, "--rerun", str(tmp_path / "same")]) == 0
    out = capsys.readouterr().out
    assert "1 runs: 1 stand as recorded" in out and "simulating 0" in out
    assert not (tmp_path / "same" / "runs").exists()
    # a turn classified later changes a decision: that run is simulated with the change
    late = ["resupervise", str(l_run), "--set", "supervisor.classify.turn_tau_s=2.0"]
    assert main([*late, "--rerun", str(tmp_path / "late"), "--workers", "1"]) == 0
    out = capsys.readouterr().out
    assert "simulating 1 (1 changed, 0 inexact)" in out
    (rerun,) = (tmp_path / "late" / "runs").iterdir()
    assert rerun.name == "__".join(l_run.parts[-3:])
    config = yaml.safe_load((rerun / "config.yaml").read_text())
    assert config["supervisor"]["classify"]["turn_tau_s"] == 2.0
    recorded = json.loads((l_run / "summary.json").read_text())["success"]
    now = json.loads((rerun / "summary.json").read_text())["success"]
    assert f"successes {int(recorded)} -> {int(now)} of 1" in out
    assert main(["resupervise", str(l_run), "--rerun", str(tmp_path / "x")]) == 2
    assert "give at least one --set" in capsys.readouterr().err
