"""The replay platform on TUM RGB-D and EuRoC/ASL folders: layout detection, times,
intrinsics, depth truth, angular velocity (motion capture, gyro), and bad files."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest
from support import recordings
from support.recordings import T0, quaternion
from tauframe.plugins.platforms.replay import ReplayConfig, ReplayPlatform

from tauframe.core.synthetic import PlaneScene
from tauframe.core.types import Frame
from tauframe.errors import DataError
from tauframe.io.datafiles import quaternion_matrix

TAUFRAME = str(Path(sys.executable).with_name("tauframe"))
#: 30 Hz camera, turning at 0.6 rad/s while driving at 1 m/s towards a wall 5 m away
SCENE = PlaneScene(width=160, height=120, fps=30.0, z0=5.0, v=1.0, yaw_rate=0.6, seed=4)


def write_tum(folder: Path, frames: list[Frame], header: str = "") -> Path:
    return recordings.write_tum(folder, frames, SCENE, header)


def write_euroc(folder: Path, frames: list[Frame]) -> Path:
    return recordings.write_euroc(folder, frames, SCENE)


def frames_of(**kw: Any) -> list[Frame]:
    with ReplayPlatform(ReplayConfig(**kw)) as platform:
        return list(platform.frames())


@pytest.fixture
def scene_frames() -> list[Frame]:
    return list(SCENE.frames(6))


def test_tum_folder_is_detected_with_times_pose_depth_and_omega(
    tmp_path: Path, scene_frames: list[Frame]
) -> None:
    folder = write_tum(tmp_path / "tum", scene_frames)
    k = scene_frames[0].camera
    platform = ReplayPlatform(
        ReplayConfig(path=str(folder), camera={"fx": k.fx, "fy": k.fy, "cx": k.cx, "cy": k.cy})
    )
    assert platform.source == "tum" and platform.total_frames == 6
    got = list(platform.frames())
    assert [f.t - T0 for f in got] == pytest.approx([f.t for f in scene_frames], abs=1e-5)
    np.testing.assert_array_equal(got[2].image, scene_frames[2].image)  # colour -> grey
    for f, want in zip(got, scene_frames, strict=True):
        assert f.truth is not None and want.truth is not None
        # the 100 Hz trajectory, interpolated at the image times (slerp), gives the
        # constant turn rate exactly, in the camera frame
        np.testing.assert_allclose(f.omega, SCENE.omega(), atol=1e-4)  # 1 us stamps
        assert f.truth.v_forward == pytest.approx(want.truth.v_forward, rel=0.01)
        assert f.truth.depth is not None and want.truth.depth is not None
        np.testing.assert_allclose(f.truth.depth, want.truth.depth, atol=2e-4)  # 1/5000 m
        # poses relative to the first frame (the world of KITTI's poses.txt)
        assert f.truth.yaw == pytest.approx(0.6 * (f.t - got[0].t), abs=1e-6)


def test_tum_header_names_the_freiburg_calibration(
    tmp_path: Path, scene_frames: list[Frame]
) -> None:
    header = "# file: 'rgbd_dataset_freiburg1_rpy.bag'\n"
    big = PlaneScene(width=640, height=480, fps=30.0, z0=5.0, v=1.0, seed=4)
    folder = write_tum(tmp_path / "fr1", list(big.frames(2)), header)
    with ReplayPlatform(ReplayConfig(path=str(folder))) as platform:
        got = list(platform.frames())
    assert (got[0].camera.fx, got[0].camera.cy) == (517.3, 255.3)
    assert platform._rec is not None and platform._rec.distortion is not None  # undistorted
    write_tum(tmp_path / "small", scene_frames[:2], header)
    with pytest.raises(
        DataError, match=r"rgb.txt: the TUM Freiburg 1 calibration: principal point \(318.6"
    ):  # not a 640x480 Kinect image: the intrinsics check names where they came from
        frames_of(path=str(tmp_path / "small"), source="tum")


def test_euroc_folder_gives_intrinsics_and_gyro_rate_in_the_camera_frame(
    tmp_path: Path, scene_frames: list[Frame]
) -> None:
    folder = write_euroc(tmp_path / "euroc", scene_frames)
    platform = ReplayPlatform(ReplayConfig(path=str(folder)))
    assert platform.source == "euroc"
    got = list(platform.frames())
    assert len(got) == 6
    assert [f.t - got[0].t for f in got] == pytest.approx([f.t for f in scene_frames], abs=1e-6)
    k, want = got[0].camera, scene_frames[0].camera
    assert (k.fx, k.fy, k.cx, k.cy) == pytest.approx((want.fx, want.fy, want.cx, want.cy))
    for f in got:  # body-frame gyro rotated back through T_BS
        np.testing.assert_allclose(f.omega, SCENE.omega(), atol=1e-9)
    assert got[0].truth is None
    off = frames_of(path=str(folder / "mav0"), omega_from_poses=False)
    assert off[1].omega is None  # the mav0 folder itself is found too


# --- bad files: one line naming file and line, or a counted skip -----------------


def test_tum_bad_listing_lines_name_file_and_line(
    tmp_path: Path, scene_frames: list[Frame]
) -> None:
    folder = write_tum(tmp_path / "tum", scene_frames[:4])
    rgb = (folder / "rgb.txt").read_text().splitlines()
    (folder / "rgb.txt").write_text("\n".join([*rgb[:3], "abc rgb/x.png", *rgb[4:]]) + "\n")
    with pytest.raises(DataError, match=r"rgb.txt:4: expected a timestamp, got 'abc'"):
        frames_of(path=str(folder))
    (folder / "rgb.txt").write_text("\n".join([*rgb[:3], "1305031250.5", *rgb[4:]]) + "\n")
    with pytest.raises(DataError, match=r"rgb.txt:4: expected 'timestamp filename'"):
        frames_of(path=str(folder))
    swapped = [rgb[0], rgb[1], rgb[3], rgb[2], *rgb[4:]]
    (folder / "rgb.txt").write_text("\n".join(swapped) + "\n")
    with pytest.raises(DataError, match=r"rgb.txt:4: timestamps must increase"):
        frames_of(path=str(folder))
    with ReplayPlatform(ReplayConfig(path=str(folder), on_bad_frame="skip")) as platform:
        got = list(platform.frames())
    assert len(got) == 3 and platform.metrics()["frames_skipped"] == 1


def test_tum_bad_trajectory_lines_name_file_and_line(
    tmp_path: Path, scene_frames: list[Frame]
) -> None:
    folder = write_tum(tmp_path / "tum", scene_frames[:3])
    gt = (folder / "groundtruth.txt").read_text().splitlines()
    cases = {
        "1 2 3 4 5 6 7": r"groundtruth.txt:3: expected 8 numbers \(t, position, quaternion\)",
        "1 2 3 4 0 0 0 2": r"groundtruth.txt:3: quaternion norm 2; expected a unit quaternion",
        "1 2 3 nan 0 0 0 1": r"groundtruth.txt:3: a number is nan; expected a finite number",
    }
    for line, message in cases.items():
        (folder / "groundtruth.txt").write_text("\n".join([gt[0], gt[1], line, *gt[3:]]) + "\n")
        with pytest.raises(DataError, match=message):
            frames_of(path=str(folder))
    (folder / "groundtruth.txt").write_text("\n".join([gt[0], gt[2], gt[1], *gt[3:]]) + "\n")
    with pytest.raises(DataError, match=r"groundtruth.txt:3: timestamps must increase"):
        frames_of(path=str(folder))
    (folder / "groundtruth.txt").write_text("# nothing\n")
    with pytest.raises(DataError, match=r"groundtruth.txt: no entries in this file"):
        frames_of(path=str(folder))


def test_tum_frames_outside_the_trajectory_have_no_truth(
    tmp_path: Path, scene_frames: list[Frame]
) -> None:
    folder = write_tum(tmp_path / "tum", scene_frames[:4])
    gt = (folder / "groundtruth.txt").read_text().splitlines()
    (folder / "groundtruth.txt").write_text("\n".join(gt[:11]) + "\n")  # ends at 0.04 s
    got = frames_of(path=str(folder))
    assert got[1].omega is not None and got[3].omega is None
    assert got[3].truth is not None and got[3].truth.v_forward is None  # depth only
    assert got[3].truth.depth is not None


def test_tum_bad_depth_map_is_an_error_or_a_counted_skip(
    tmp_path: Path, scene_frames: list[Frame]
) -> None:
    folder = write_tum(tmp_path / "tum", scene_frames[:4])
    bad = sorted((folder / "depth").iterdir())[2]
    bad.write_bytes(b"not a png")
    with pytest.raises(DataError, match=rf"{bad.name}: frame 2: cannot read this depth map"):
        frames_of(path=str(folder))
    with ReplayPlatform(ReplayConfig(path=str(folder), on_bad_frame="skip")) as platform:
        got = list(platform.frames())
    assert [f.index for f in got] == [0, 1, 3] and platform.metrics()["frames_skipped"] == 1
    cv2.imwrite(str(bad), np.zeros((10, 10), np.uint16))
    with pytest.raises(DataError, match=r"frame 2: depth map size 10x10 differs"):
        frames_of(path=str(folder))
    (folder / "rgb" / sorted(p.name for p in (folder / "rgb").iterdir())[1]).unlink()
    with pytest.raises(DataError, match=r"frame 1: cannot read this image"):
        frames_of(path=str(folder))


def test_euroc_bad_files_name_file_and_line(tmp_path: Path, scene_frames: list[Frame]) -> None:
    folder = write_euroc(tmp_path / "euroc", scene_frames[:3])
    cam, imu = folder / "mav0" / "cam0", folder / "mav0" / "imu0"
    csv = (cam / "data.csv").read_text().splitlines()
    (cam / "data.csv").write_text("\n".join([csv[0], csv[1], "12x,a.png", *csv[3:]]) + "\n")
    with pytest.raises(DataError, match=r"cam0/data.csv:3: expected a timestamp, got '12x'"):
        frames_of(path=str(folder))
    (cam / "data.csv").write_text("\n".join(csv) + "\n")
    rows = (imu / "data.csv").read_text().splitlines()
    (imu / "data.csv").write_text("\n".join([*rows[:5], "1,2", *rows[5:]]) + "\n")
    with pytest.raises(DataError, match=r"imu0/data.csv:6: expected timestamp and 3 rates"):
        frames_of(path=str(folder))
    (imu / "data.csv").write_text("\n".join(rows) + "\n")
    yaml = (cam / "sensor.yaml").read_text()
    (cam / "sensor.yaml").write_text(yaml.replace("data: [", "data: [7.0, "))
    with pytest.raises(DataError, match=r"cam0/sensor.yaml: T_BS: expected 16 finite numbers"):
        frames_of(path=str(folder))
    (cam / "sensor.yaml").write_text(yaml.replace("intrinsics: [", "intrinsics: [-1, "))
    with pytest.raises(DataError, match=r"sensor.yaml: intrinsics: expected 4 numbers"):
        frames_of(path=str(folder))
    (cam / "sensor.yaml").write_text("T_BS: [1, 2\nfoo: : :\n")
    with pytest.raises(DataError, match=r"cam0/sensor.yaml:\d+: cannot read this sensor.yaml"):
        frames_of(path=str(folder))


def test_tum_bad_file_through_the_cli_is_one_line_exit_2(
    tmp_path: Path, scene_frames: list[Frame]
) -> None:
    folder = write_tum(tmp_path / "tum", scene_frames[:3])
    gt = (folder / "groundtruth.txt").read_text().splitlines()
    (folder / "groundtruth.txt").write_text("\n".join([gt[0], "1 2 3", *gt[1:]]) + "\n")
    config = tmp_path / "c.yaml"
    config.write_text(f"version: 1\nplatform: {{type: replay, path: '{folder}'}}\n")
    done = subprocess.run(
        [TAUFRAME, "run", str(config), "--out", str(tmp_path / "out"), "--quiet"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "groundtruth.txt:2: expected 8 numbers" in lines[0]


def test_quaternion_matrix_is_a_rotation() -> None:
    q = np.array([-0.5392, -0.6519, 0.1554, 0.5101])
    R = quaternion_matrix(*(q / np.linalg.norm(q)))
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    np.testing.assert_allclose(quaternion(R), q / np.linalg.norm(q), atol=1e-9)


@pytest.mark.data
def test_tum_shared_excerpt_replays_with_calibration_depth_and_rotation(
    shared_data: Path,
) -> None:
    with ReplayPlatform(ReplayConfig(path=str(shared_data / "tum_fr1_rpy_f600-659"))) as p:
        assert p.source == "tum"
        got = list(p.frames())
    assert len(got) == 60
    cam = got[0].camera
    assert (cam.fx, cam.fy, cam.cx, cam.cy, cam.width, cam.height) == (
        517.3, 516.5, 318.6, 255.3, 640, 480,
    )  # fmt: skip
    rates = np.array([np.linalg.norm(f.omega) for f in got if f.omega is not None])
    assert len(rates) == 60 and rates.max() > 1.5  # README: rotating fast
    depths = [f.truth.depth for f in got if f.truth is not None and f.truth.depth is not None]
    assert len(depths) == 60 and 0.5 < float(np.nanmedian(depths[0])) < 3.0  # a desk, metres
    moved = got[-1].truth.T_world_cam[:3, 3] if got[-1].truth is not None else None
    assert moved is not None and np.linalg.norm(moved) < 0.1  # README: 0.04 m net
