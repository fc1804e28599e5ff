"""Integers that reach OpenCV are bounded at validation (issue 14, item 9), NaN is
called NaN, and a folder given as a config is called a folder: each one line, exit 2,
from ``tauframe validate`` (which used to pass them) as from ``tauframe run``."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from tauframe.cli import main
from tauframe.config.errors import MAX_INT
from tauframe.config.model import validate
from tauframe.errors import ConfigError
from tauframe.extend.registry import Registry

ROOT = Path(__file__).resolve().parents[2]
DEMO = str(ROOT / "configs" / "demo.yaml")
HUGE = "99999999999999999999999999"
BASE = {"platform": {"type": "synthetic", "frames": 5}}

#: --set that reached OpenCV (or numpy) unbounded -> the fragment of its one line
OVERS = {
    f"supervisor.redetect.max_features={HUGE}": "less than or equal to 100000",
    "supervisor.redetect.max_features=100001": "less than or equal to 100000",
    "detector.n_levels=99999999999": "less than or equal to 32",
    "detector.edge_threshold=99999999999": "less than or equal to 1024",
    "detector.patch_size=100000": "less than or equal to 1024",
    "detector.fast_threshold=256": "less than or equal to 255",
    "detector.scale_factor=8": "less than or equal to 4",
    "flow.win_size=99999999999": "less than or equal to 255",
    "flow.max_level=3000000000": "less than or equal to 16",
    "flow.max_iter=99999999999": "less than or equal to 10000",
    "platform.width=99999999999": "less than or equal to 4096",
    f"seed={HUGE}": f"must be at most {MAX_INT} in magnitude",
    f"platform.frames={HUGE}": f"must be at most {MAX_INT} in magnitude",  # no bound of its own
    "platform.fps=.nan": "must be a finite number (got nan)",  # was: "must be <= 1000"
}


@pytest.mark.parametrize("override", sorted(OVERS))
def test_out_of_range_integers_fail_validate_in_one_line(
    override: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["validate", DEMO, "--set", override]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    key = override.partition("=")[0]
    assert line.startswith(f"tauframe: error: {DEMO}: {key}: "), line
    assert OVERS[override] in line, line


@pytest.mark.parametrize(
    ("section", "field", "most"),
    [
        ("detector", {"type": "fast", "fast_threshold": 256}, 255),
        ("detector", {"type": "shi_tomasi", "block_size": 256}, 255),
        ("flow", {"type": "farneback", "max_iter": 101}, 100),
        ("flow", {"type": "farneback", "win_size": 256}, 255),
        ("flow", {"type": "farneback", "max_level": 17}, 16),
    ],
)
def test_other_stages_bound_their_opencv_integers(
    registry: Registry, section: str, field: dict[str, object], most: int
) -> None:
    with pytest.raises(ConfigError, match=f"less than or equal to {most}"):
        validate({**BASE, section: field}, registry, "t.yaml")
    ok = {k: (most if isinstance(v, int) else v) for k, v in field.items()}
    validate({**BASE, section: ok}, registry, "t.yaml")  # the bound itself is allowed


def test_budgets_are_bounded_like_max_features(registry: Registry) -> None:
    budget = {"x0": 0, "x1": 1, "n": 100_001}
    with pytest.raises(ConfigError, match=r"budgets.0.n: must be less than or equal to 100000"):
        validate({**BASE, "supervisor": {"redetect": {"budgets": [budget]}}}, registry, "t.yaml")


def test_orb_levels_too_many_for_the_image_are_one_line(tmp_path: Path) -> None:
    """Which pyramid level rounds to no pixels depends on the image: checked at the
    first frame, in the words of the field (OpenCV asserted in resize)."""
    from tauframe.plugins.detectors.orb import OrbConfig, OrbDetector, max_levels

    image = (np.random.default_rng(0).random((480, 640)) * 255).astype(np.uint8)
    for scale in (1.2, 2.0, 4.0):
        most = max_levels(scale, 640, 480)
        if most <= 32:
            OrbDetector(OrbConfig(scale_factor=scale, n_levels=most)).detect(image, None, 50)
            cv2.ORB_create(50, scale, most).detect(image)  # OpenCV agrees: most works
        if most < 32:
            with pytest.raises(ConfigError, match=rf"detector.n_levels: {most + 1} levels"):
                OrbDetector(OrbConfig(scale_factor=scale, n_levels=most + 1)).detect(
                    image, None, 50
                )
    out = tmp_path / "run"
    run = ["run", DEMO, "--out", str(out), "--quiet", "--no-plots", "--max-frames", "2"]
    assert main([*run, "--set", "detector.scale_factor=2", "--set", "detector.n_levels=12"]) == 2


def test_a_folder_given_as_config_is_called_a_folder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    for argv in (["validate", str(tmp_path)], ["run", str(tmp_path)]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err == f"tauframe: error: {tmp_path}: is a folder; expected a config file (YAML)\n"
    sweep = tmp_path / "s.yaml"
    sweep.write_text(f"base: {tmp_path}\n")
    assert main(["sweep", str(sweep), "--dry-run"]) == 2
    assert "is a folder; expected a config file" in capsys.readouterr().err
