"""Impossible intrinsics are refused wherever they enter (issue 14, item 2): a KITTI
calib.txt, a config's ``camera:``, a bag's camera_info, the field of view; and the
intrinsics a run used are in its summary.json."""

from __future__ import annotations

import json
import math
from pathlib import Path
from types import SimpleNamespace

import cv2
import numpy as np
import pytest
from tauframe.plugins.platforms.replay import ReplayConfig, ReplayPlatform

from tauframe.cli import main
from tauframe.config.settings import Intrinsics
from tauframe.core.synthetic import PlaneScene
from tauframe.core.types import CameraModel, camera_for
from tauframe.errors import DataError
from tauframe.io.datafiles import read_calib
from tauframe.ros.convert import intrinsics_of

SCENE = PlaneScene(width=160, height=120, hfov_rad=math.radians(70.0), fps=10.0, v=1.0, seed=3)
KITTI = "P0: {fx} 0 {cx} 0 0 {fy} {cy} 0 0 0 1 0\nP1: 718 0 600 -386 0 718 180 0 0 0 1 0\n"


def kitti(tmp_path: Path, fx: str = "140", fy: str = "140", cx: str = "80", cy: str = "60") -> Path:
    folder = tmp_path / "seq"
    (folder / "image_0").mkdir(parents=True)
    for f in SCENE.frames(4):
        assert cv2.imwrite(str(folder / "image_0" / f"{f.index:06d}.png"), f.image)
    (folder / "calib.txt").write_text(KITTI.format(fx=fx, fy=fy, cx=cx, cy=cy))
    return folder


@pytest.mark.parametrize(
    ("values", "expected"),
    [
        ({"fx": "-718"}, r"calib.txt:1: P0: fx = -718: focal lengths must be > 0"),
        ({"fx": "0"}, r"calib.txt:1: P0: fx = 0: focal lengths must be > 0"),
        ({"fy": "nan"}, r"calib.txt:1: P0: fy = nan: intrinsics must be finite"),
        ({"cx": "-3"}, r"calib.txt:1: P0: principal point \(-3, 60\): expected cx, cy >= 0"),
    ],
)
def test_calib_impossible_values_are_refused(
    tmp_path: Path, values: dict[str, str], expected: str
) -> None:
    folder = kitti(tmp_path, **values)
    with pytest.raises(DataError, match=expected):
        read_calib(folder / "calib.txt")
    with pytest.raises(DataError, match=expected):
        ReplayPlatform(ReplayConfig(path=str(folder)))


def test_calib_principal_point_outside_the_image_is_refused_at_the_first_frame(
    tmp_path: Path,
) -> None:
    folder = kitti(tmp_path, cx="600", cy="180")  # KITTI's, for 160x120 images
    platform = ReplayPlatform(ReplayConfig(path=str(folder)))
    match = r"calib.txt: P0: principal point \(600, 180\) is outside the 160x120 image"
    with pytest.raises(DataError, match=match):
        next(iter(platform.frames()))


def test_cli_negative_focal_length_is_one_line_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder = kitti(tmp_path, fx="-718")
    cfg = tmp_path / "r.yaml"
    cfg.write_text(f"platform: {{type: replay, path: {folder}}}\n")
    assert main(["run", str(cfg), "--out", str(tmp_path / "o"), "--quiet", "--no-plots"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "calib.txt:1: P0: fx = -718" in err, err
    assert not (tmp_path / "o").exists()


def test_config_camera_outside_the_image_is_refused(tmp_path: Path) -> None:
    folder = kitti(tmp_path)
    k = {"fx": 140.0, "fy": 140.0, "cx": 800.0, "cy": 60.0}
    platform = ReplayPlatform(ReplayConfig(path=str(folder), camera=Intrinsics(**k)))
    with pytest.raises(DataError, match=r"^platform.camera: principal point \(800, 60\)"):
        next(iter(platform.frames()))


@pytest.mark.parametrize("bad", [{"fx": -1.0}, {"cx": -1.0}, {"cy": math.nan}, {"fy": math.inf}])
def test_config_intrinsics_model_refuses_impossible_values(bad: dict[str, float]) -> None:
    from pydantic import ValidationError

    with pytest.raises(ValidationError):
        Intrinsics(**{"fx": 100.0, "fy": 100.0, "cx": 50.0, "cy": 50.0, **bad})


def test_camera_info_k_is_checked() -> None:
    ok = intrinsics_of(SimpleNamespace(k=[500, 0, 320, 0, 500, 240, 0, 0, 1]), "b: /info")
    assert (ok.fx, ok.fy, ok.cx, ok.cy) == (500, 500, 320, 240)
    with pytest.raises(DataError, match=r"^b: /info: K: fx = 0: focal lengths must be > 0"):
        intrinsics_of(SimpleNamespace(k=[0.0] * 9), "b: /info")  # an uncalibrated driver
    with pytest.raises(DataError, match=r"^b: /info: K: expected 9 numbers, got 4"):
        intrinsics_of(SimpleNamespace(k=[1, 2, 3, 4]), "b: /info")
    k = Intrinsics(fx=500, fy=500, cx=320, cy=240)
    with pytest.raises(DataError, match=r"^b: /info: principal point \(320, 240\) is outside"):
        camera_for(k, 60.0, 160, 120, "b: /info")


def test_hfov_and_camera_model_are_checked() -> None:
    with pytest.raises(DataError, match=r"platform.hfov_deg: 180"):
        camera_for(None, 180.0, 640, 480)
    with pytest.raises(DataError, match=r"^camera intrinsics: fx = -718"):
        CameraModel(-718.0, 718.0, 600.0, 180.0, 1241, 376)  # the last net, any reader


def test_summary_records_the_intrinsics_used(tmp_path: Path) -> None:
    folder = kitti(tmp_path, fx="150", fy="151", cx="79", cy="61")
    cfg = tmp_path / "r.yaml"
    cfg.write_text(f"platform: {{type: replay, path: {folder}}}\n")
    out = tmp_path / "o"
    assert main(["run", str(cfg), "--out", str(out), "--quiet", "--no-plots"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    expected = {"fx": 150.0, "fy": 151.0, "cx": 79.0, "cy": 61.0, "width": 160, "height": 120}
    assert summary["camera"] == expected
    assert np.isfinite(summary["frames"])
