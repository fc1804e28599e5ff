"""``tauframe analyze``: the configured controllers in the corridor model, checked
against the closed forms of tauframe.analysis.theory with the same camera and ROI geometry."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from tauframe.analysis import theory
from tauframe.cli import main
from tauframe.core.types import CameraModel

ROOT = Path(__file__).resolve().parents[2]

CONFIG = """\
version: 1
platform: {type: synthetic, width: 640, height: 480, hfov_deg: 70}
controllers:
  balance: {type: tau_balancing, v: 0.5, kf: 0.3, km: 0.05}
  balance_plane: {type: tau_balancing, v: 0.5, kf: 0.3, km: 0.05, tau_from: plane, align_k: 3.0}
  wall: {type: single_wall, roi: fl, side: left, k: 0.5, c: 1.0, v: 0.5}
  wall_auto: {type: single_wall, roi: fr, side: right, k: 3.0, c: auto, v: 0.5}
  wall_align: {type: single_wall, roi: fl, side: left, k: 0.5, c: 1.0, v: 0.5, align_k: 2.0}
  wall_plane: {type: single_wall, roi: fl, side: left, k: 0.5, c: 1.0, v: 0.5, align_k: 2.0,
               tau_from: plane}
  corner: {type: turn}
  diff: {type: tau_difference}
supervisor:
  sense_act: {sense_s: 0.4, act_s: 0.25}
  rules:
    - {when: corridor, use: balance}
    - {when: wall_left, use: wall}
    - {when: turn, use: corner}
"""


def analyze(capsys: pytest.CaptureFixture[str], *args: str) -> dict[str, Any]:
    assert main(["analyze", *args, "--json"]) == 0
    out: dict[str, Any] = json.loads(capsys.readouterr().out)
    return out


def as_complex(pairs: list[list[float]]) -> list[complex]:
    return [complex(re, im) for re, im in pairs]


@pytest.fixture
def config(tmp_path: Path) -> Path:
    path = tmp_path / "control.yaml"
    path.write_text(CONFIG)
    return path


CAM = CameraModel.from_hfov(640, 480, math.radians(70.0))
A_FL = theory.viewing_angle(640 * 1.5 / 12, CAM)
A_L = theory.viewing_angle(640 * 4 / 12, CAM)


def test_analyze_demo_balancing_matches_closed_form(capsys: pytest.CaptureFixture[str]) -> None:
    rep = analyze(capsys, str(ROOT / "configs" / "demo.yaml"))
    assert rep["camera"]["width"] == 640 and rep["camera"]["hfov_deg"] == pytest.approx(70.0)
    assert rep["half_width_m"] == 1.0
    bal = rep["controllers"]["balance"]
    expected = theory.balancing_eigenvalues(0.1, 0.01, A_FL, A_L, 1.0, 0.5)  # the defaults
    for got, want in zip(as_complex(bal["eigenvalues"]), expected, strict=True):
        assert got == pytest.approx(want, rel=1e-4)
    assert bal["oscillatory"] is False and bal["stable"] is True
    assert bal["rest_point"]["y_m"] == pytest.approx(0.0, abs=1e-9)


def test_analyze_each_controller(config: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rep = analyze(capsys, str(config), "--half-width", "0.8")
    ctrl = rep["controllers"]
    r, v = 0.8, 0.5
    bal = theory.balancing_eigenvalues(0.3, 0.05, A_FL, A_L, r, v)
    assert as_complex(ctrl["balance"]["eigenvalues"]) == pytest.approx(list(bal), rel=1e-4)
    # single wall, fixed c: the paper's eigenvalues, oscillatory as k < 4 / (f c^2)
    wall = ctrl["wall"]
    assert wall["oscillatory"] is True
    sw = theory.single_wall_eigenvalues(0.5, 1.0, A_FL)
    assert as_complex(wall["eigenvalues"]) == pytest.approx(list(sw), rel=1e-4)
    assert wall["period_s"] == pytest.approx(2 * math.pi / sw[1].imag, rel=1e-4)
    assert wall["rest_point"]["y_m"] == pytest.approx(
        theory.single_wall_rest(1.0, A_FL, r, v, "left"), abs=1e-6
    )
    step = theory.sense_act_map(theory.single_wall_jacobian(0.5, 1.0, A_FL, v), 0.4, 0.25, 0.25)
    sampled = wall["sense_act"]
    assert sampled["cycle_s"] == pytest.approx(0.65)
    assert sorted(abs(complex(*m)) for m in sampled["multipliers"]) == pytest.approx(
        sorted(abs(m) for m in np.linalg.eigvals(step)), rel=1e-4
    )
    # c: auto is taken on the centre line, which is then the rest point
    auto = ctrl["wall_auto"]
    c_auto = theory.wall_tau(-A_FL, 0.0, 0.0, r, v)
    assert auto["c_s"] == pytest.approx(c_auto)
    assert auto["rest_point"]["y_m"] == pytest.approx(0.0, abs=1e-6)
    assert as_complex(auto["eigenvalues"]) == pytest.approx(
        list(theory.single_wall_eigenvalues(3.0, c_auto, A_FL)), rel=1e-4
    )
    assert auto["oscillatory"] is (4 / (theory.cot(A_FL) * c_auto**2) > 3.0)
    for name in ("corner", "diff"):
        assert ctrl[name]["analysed"] is False and ctrl[name]["reason"]
        assert ctrl[name]["eigenvalues"] == []


def test_analyze_single_wall_align_damps_as_the_closed_form(
    config: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # the law steers through the model's plane fits (theory.roi_wall): the numerical
    # linearisation must match lambda^2 + (k f c + align_k) lambda + k f
    rep = analyze(capsys, str(config), "--half-width", "0.8")
    got = as_complex(rep["controllers"]["wall_align"]["eigenvalues"])
    want = theory.single_wall_eigenvalues(0.5, 1.0, A_FL, align_k=2.0)
    assert got == pytest.approx(list(want), rel=1e-4)
    # the heading term damps: the plain law oscillates, this one does not, and its
    # slow (distance) mode is the slower for it
    plain = as_complex(rep["controllers"]["wall"]["eigenvalues"])
    assert rep["controllers"]["wall"]["oscillatory"] is True
    assert rep["controllers"]["wall_align"]["oscillatory"] is False
    assert max(z.real for z in plain) < max(z.real for z in got) < 0.0


def test_analyze_single_wall_plane_tau_drops_the_heading_from_the_tau_term(
    config: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # tau_from: plane reads the tau parallel to the fitted wall: through the law, the
    # linearisation must match lambda^2 + align_k lambda + k f (no k f c damping)
    rep = analyze(capsys, str(config), "--half-width", "0.8")
    got = as_complex(rep["controllers"]["wall_plane"]["eigenvalues"])
    want = theory.single_wall_eigenvalues(0.5, 1.0, A_FL, align_k=2.0, heading_free=True)
    assert got == pytest.approx(list(want), rel=1e-4)
    # k f = 0.5 cot(27.7 deg) ~ 0.95 < (align_k / 2)^2 = 1: overdamped, and its slow
    # (distance) mode is faster than the reading law's (-0.78 against -0.37 1/s): there
    # the tau term's heading share over-damps the distance
    assert rep["controllers"]["wall_plane"]["oscillatory"] is False
    align = as_complex(rep["controllers"]["wall_align"]["eigenvalues"])
    assert max(z.real for z in got) < 1.5 * max(z.real for z in align) < 0.0


def test_analyze_balancing_plane_tau_frees_the_offset_mode_from_the_geometry(
    config: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # through the law on the model's plane fits: lambda^2 + align_k lambda + C, the
    # pairs' heading share of the damping gone
    for hw in ("0.8", "2.0"):
        rep = analyze(capsys, str(config), "--half-width", hw)
        got = as_complex(rep["controllers"]["balance_plane"]["eigenvalues"])
        pairs = [(0.3, A_FL), (0.05, A_L)]
        want = theory.pairs_eigenvalues(pairs, float(hw), 0.5, align_k=3.0, heading_free=True)
        assert got == pytest.approx(list(want), rel=1e-4)
        # the same at both widths: the offset's mode no longer slows with the width
        assert max(z.real for z in got) == pytest.approx(-0.676, abs=0.01)
    # the law as read, 2 m half-width: its slow mode C / B is about 7 times slower
    plain = as_complex(rep["controllers"]["balance"]["eigenvalues"])
    assert max(z.real for z in plain) > 0.2 * max(z.real for z in got)


def test_analyze_camera_options_and_set(config: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rep = analyze(
        capsys,
        str(config),
        "--hfov-deg",
        "90",
        "--width",
        "320",
        "--set",
        "controllers.balance.kf=0.6",
    )
    assert rep["camera"]["width"] == 320 and "--hfov-deg" in rep["camera"]["source"]
    cam = CameraModel.from_hfov(320, 240, math.radians(90.0))
    a_f, a_m = theory.viewing_angle(320 * 1.5 / 12, cam), theory.viewing_angle(320 * 4 / 12, cam)
    assert rep["roi_angles_deg"]["fl"] == pytest.approx(math.degrees(a_f))
    expected = theory.balancing_eigenvalues(0.6, 0.05, a_f, a_m, 1.0, 0.5)
    got = as_complex(rep["controllers"]["balance"]["eigenvalues"])
    assert got == pytest.approx(list(expected), rel=1e-4)


def test_analyze_replay_without_intrinsics_uses_defaults(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "r.yaml"
    path.write_text(
        "platform: {type: replay, path: nowhere}\nsupervisor: {sense_act: {enabled: false}}\n"
    )
    rep = analyze(capsys, str(path))
    assert rep["camera"]["width"] == 640 and rep["camera"]["hfov_deg"] == pytest.approx(60.0)
    assert rep["sense_act"] is None
    assert rep["controllers"]["balance"]["sense_act"] is None


def test_analyze_columns_average_changes_the_model(
    config: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    one = analyze(capsys, str(config))["controllers"]["balance"]
    many = analyze(capsys, str(config), "--columns", "5")["controllers"]["balance"]
    assert many["closed_form_eigenvalues"] is None
    assert one["closed_form_eigenvalues"] is not None
    slow_one, slow_many = (max(e[0] for e in r["eigenvalues"]) for r in (one, many))
    assert abs(slow_one - slow_many) > 1e-3


def test_analyze_text_report(config: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["analyze", str(config)]) == 0
    out = capsys.readouterr().out
    assert "wall (single_wall)" in out and "oscillates" in out
    assert "corner (turn)\n  not analysed:" in out


def test_analyze_bad_arguments_exit_2(config: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["analyze", str(config), "--half-width", "-1"]) == 2
    assert "--half-width: must be > 0 m (got -1.0)" in capsys.readouterr().err
    assert main(["analyze", str(config), "--set", "controllers.wall.roi=zz"]) == 2
    assert "controllers.wall: ROI 'zz' is not in the layout" in capsys.readouterr().err


def test_analyze_reads_a_nested_camera_and_world() -> None:
    """The pybullet platform's shape: ``camera: {width, height, hfov_rad}`` and
    ``world: {width_m}``."""
    from types import SimpleNamespace

    from tauframe.analysis.analyze import camera_of, half_width_of

    platform = SimpleNamespace(
        type="pybullet",
        camera=SimpleNamespace(width=320, height=240, hfov_rad=1.5),
        world=SimpleNamespace(width_m=3.85),
    )
    cam, source = camera_of(platform, None, None)
    assert (cam.width, cam.height) == (320, 240)
    assert cam.fx == pytest.approx(160 / math.tan(0.75))
    assert source == "pybullet hfov_rad, pybullet width"
    assert half_width_of(platform, None) == (pytest.approx(1.925), "pybullet world width_m / 2")
    assert half_width_of(platform, 0.7)[0] == 0.7


def test_analyze_replay_intrinsics(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "r.yaml"
    path.write_text(
        "platform: {type: replay, path: x, camera: {fx: 700.0, fy: 700.0, cx: 610.0, cy: 180.0}}\n"
    )
    rep = analyze(capsys, str(path))
    assert rep["camera"]["width"] == 1220 and rep["camera"]["fx"] == 700.0
    assert rep["roi_angles_deg"]["fl"] == pytest.approx(
        math.degrees(math.atan2(610.0 - 1220 * 1.5 / 12, 700.0))
    )


def test_analyze_flags_weaving_reference_gains(capsys: pytest.CaptureFixture[str]) -> None:
    """The reference code's gains at 0.5 m/s: the continuous model says stable, the
    sense/act cycle makes them weave (docs/control.md)."""
    demo = str(ROOT / "configs" / "demo.yaml")
    gains = ["--set", "controllers.balance.kf=0.2", "--set", "controllers.balance.km=0.1"]
    bal = analyze(capsys, demo, *gains)["controllers"]["balance"]
    assert bal["stable"] is True and bal["oscillatory"] is False
    assert bal["sense_act"]["stable"] is False and bal["sense_act"]["oscillatory"] is True
    assert main(["analyze", demo, *gains]) == 0
    assert "it weaves" in capsys.readouterr().out
