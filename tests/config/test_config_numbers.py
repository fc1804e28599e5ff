"""Numbers a config cannot mean (issue 14): a YAML boolean where a number is expected
(``yes``, ``on``, ``true`` were taken as 1), a camera whose far plane is not beyond
its near plane."""

from __future__ import annotations

from pathlib import Path

import pytest

from tauframe.cli import main

ROOT = Path(__file__).resolve().parents[2]
DEMO = str(ROOT / "configs" / "demo.yaml")
CORRIDOR = str(ROOT / "configs" / "corridor.yaml")


@pytest.mark.parametrize("value", ["yes", "on", "true", "True"])
def test_boolean_for_a_number_is_refused(value: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["validate", DEMO, "--quiet", "--set", f"platform.fps={value}"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    assert "platform.fps: expected a number, got " in err and "booleans" in err


def test_boolean_for_a_number_in_the_file_names_its_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cfg = tmp_path / "c.yaml"
    cfg.write_text("version: 1\nplatform: {type: synthetic, frames: 3, fps: on}\n")
    assert main(["validate", str(cfg), "--quiet"]) == 2
    assert f"{cfg}:2: platform.fps: expected a number, got true" in capsys.readouterr().err


def test_booleans_and_numbers_where_they_belong_still_pass() -> None:
    assert main(["validate", DEMO, "--quiet", "--set", "platform.fps=12"]) == 0
    assert main(["validate", CORRIDOR, "--quiet", "--set", "platform.gui=false"]) == 0


def test_camera_far_plane_must_be_beyond_near(capsys: pytest.CaptureFixture[str]) -> None:
    sets = ["--set", "platform.camera.near_m=5", "--set", "platform.camera.far_m=2"]
    assert main(["validate", CORRIDOR, "--quiet", *sets]) == 2
    assert "platform.camera.far_m: must be greater than near_m (5)" in capsys.readouterr().err
    same = ["--set", "platform.camera.near_m=2", "--set", "platform.camera.far_m=2"]
    assert main(["validate", CORRIDOR, "--quiet", *same]) == 2
