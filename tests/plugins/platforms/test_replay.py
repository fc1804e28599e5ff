"""The replay platform: image folders, videos, KITTI-style folders, and their errors."""

from __future__ import annotations

import csv
import math
import subprocess
import sys
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest
from tauframe.plugins.platforms.replay import ReplayConfig, ReplayPlatform

from tauframe.config.model import validate
from tauframe.core.pipeline import FrameResult, Pipeline
from tauframe.core.synthetic import PlaneScene
from tauframe.core.types import Command, Frame
from tauframe.errors import ConfigError, DataError
from tauframe.extend.registry import Registry

ROOT = Path(__file__).resolve().parents[3]
TAUFRAME = str(Path(sys.executable).with_name("tauframe"))
SCENE = PlaneScene(width=160, height=120, hfov_rad=math.radians(70.0), fps=30.0, yaw_rate=0.3)


def write_pngs(folder: Path, frames: list[Frame], fmt: str = "{:06d}.png") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    for f in frames:
        assert cv2.imwrite(str(folder / fmt.format(f.index)), f.image)
    return folder


def replay(**kw: Any) -> ReplayPlatform:
    return ReplayPlatform(ReplayConfig(**kw))


def frames_of(**kw: Any) -> list[Frame]:
    with replay(**kw) as platform:
        return list(platform.frames())


def test_replay_synthetic_pngs_give_the_synthetic_numbers(
    tmp_path: Path, registry: Registry
) -> None:
    """Same images, same clock, same intrinsics -> the same tracks and tau."""
    folder = write_pngs(tmp_path / "png", list(PlaneScene(width=320, height=240).frames(8)))
    common = {
        "rois": {"type": "paper5", "min_count": 3},
        "supervisor": {"redetect": {"max_features": 200, "min_tracks": 60}},
    }
    synthetic = {"type": "synthetic", "frames": 8, "width": 320, "height": 240, "hfov_deg": 70}
    recorded = {"type": "replay", "path": str(folder), "fps": 30, "hfov_deg": 70}
    runs: list[list[FrameResult]] = []
    for platform in (synthetic, recorded):
        config = validate({**common, "platform": platform}, registry, "x")
        got: list[FrameResult] = []
        Pipeline(config, registry).run(got.append)
        runs.append(got)
    a, b = runs
    assert len(a) == len(b) == 8
    assert sum(len(r.tau) for r in a) > 500
    for ra, rb in zip(a, b, strict=True):
        assert ra.frame.t == pytest.approx(rb.frame.t, abs=1e-12)
        assert ra.n_tracks == rb.n_tracks and ra.redetected == rb.redetected
        np.testing.assert_array_equal(ra.tau.ids, rb.tau.ids)
        np.testing.assert_array_equal(ra.tau.tau, rb.tau.tau)
        assert {k: v.value for k, v in ra.readings.items()} == {
            k: v.value for k, v in rb.readings.items()
        }


def test_replay_image_folder_sorted_naturally_with_fps(tmp_path: Path) -> None:
    frames = list(SCENE.frames(11))
    folder = write_pngs(tmp_path / "img", frames, fmt="img{}.png")  # img2 before img10
    got = frames_of(path=str(folder), fps=20)
    assert [f.index for f in got] == list(range(11))
    assert [f.t for f in got] == pytest.approx([i / 20 for i in range(11)])
    np.testing.assert_array_equal(got[10].image, frames[10].image)
    assert got[0].camera.width == 160 and got[0].camera.cx == 80
    assert got[0].omega is None and got[0].truth is None


def test_replay_timestamps_file_and_start_stop_stride(tmp_path: Path) -> None:
    folder = write_pngs(tmp_path / "img", list(SCENE.frames(10)))
    times = tmp_path / "times.txt"
    times.write_text("".join(f"{100 + 0.07 * i:.3f}\n" for i in range(10)))
    got = frames_of(path=str(folder), timestamps=str(times), start=2, stop=9, stride=3)
    assert [f.index for f in got] == [2, 5, 8]
    assert [f.t for f in got] == pytest.approx([100.14, 100.35, 100.56])
    assert replay(path=str(folder), start=2, stop=9, stride=3).total_frames == 3


def test_replay_data_errors_name_the_problem(tmp_path: Path) -> None:
    with pytest.raises(DataError, match=r"platform.path: .*nowhere: no such file or directory"):
        replay(path=str(tmp_path / "nowhere"))
    (tmp_path / "empty").mkdir()
    with pytest.raises(DataError, match=r"platform.path: .*empty: no images \(.bmp"):
        replay(path=str(tmp_path / "empty"))
    folder = write_pngs(tmp_path / "img", list(SCENE.frames(4)))
    with pytest.raises(DataError, match=r"platform.start: 7 is past the last of the 4 images"):
        replay(path=str(folder), start=7)
    with pytest.raises(DataError, match=r"platform.timestamps: .*absent.txt: no such file"):
        replay(path=str(folder), timestamps=str(tmp_path / "absent.txt"))
    times = tmp_path / "t.txt"
    times.write_text("0.0\n0.1\n0.1\n0.3\n")
    with pytest.raises(DataError, match=r"t.txt: timestamps must increase; line 3 \(0.1\) follows"):
        replay(path=str(folder), timestamps=str(times))
    times.write_text("0.0\n0.1\n0.2\n")
    with pytest.raises(DataError, match=r"t.txt: 3 entries for 4 images; counts must match"):
        replay(path=str(folder), timestamps=str(times))
    times.write_text("0.0\n0.1\nabc\n0.3\n")
    with pytest.raises(DataError, match=r"t.txt:3: expected numbers, got 'abc'"):
        replay(path=str(folder), timestamps=str(times))


def test_replay_unreadable_image_names_file_and_frame(tmp_path: Path) -> None:
    folder = write_pngs(tmp_path / "img", list(SCENE.frames(3)))
    (folder / "000001.png").write_bytes(b"not a png at all")
    with pytest.raises(DataError, match=r"000001.png: frame 1: cannot read this image"):
        frames_of(path=str(folder))


def test_replay_size_change_mid_stream_is_an_error(tmp_path: Path) -> None:
    folder = write_pngs(tmp_path / "img", list(SCENE.frames(3)))
    cv2.imwrite(str(folder / "000002.png"), np.zeros((60, 80), np.uint8))
    with pytest.raises(
        DataError, match=r"frame 2: size 80x60 differs from the first frame's 160x120"
    ):
        frames_of(path=str(folder))


def test_replay_stop_before_start_is_a_config_error(registry: Registry) -> None:
    with pytest.raises(ConfigError, match=r"platform: stop \(3\) must be greater than start \(5\)"):
        validate(
            {"platform": {"type": "replay", "path": ".", "start": 5, "stop": 3}}, registry, "x"
        )


def write_video(path: Path, frames: list[Frame], fps: float) -> Path:
    h, w = frames[0].image.shape
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), fps, (w, h))
    assert writer.isOpened(), "OpenCV cannot write MJPG here"
    for f in frames:
        writer.write(cv2.cvtColor(f.image, cv2.COLOR_GRAY2BGR))
    writer.release()
    return path


def test_replay_video_file_frames_times_and_stride(tmp_path: Path) -> None:
    frames = list(SCENE.frames(9))
    video = write_video(tmp_path / "clip.avi", frames, fps=15.0)
    platform = replay(path=str(video))
    assert platform.source == "video"
    got = list(platform.frames())
    assert len(got) == 9
    assert [f.t for f in got] == pytest.approx([i / 15 for i in range(9)])  # the video's rate
    assert got[0].image.shape == (120, 160) and got[0].image.dtype == np.uint8
    error = np.abs(got[4].image.astype(float) - frames[4].image.astype(float)).mean()
    assert error < 4.0  # MJPG is lossy, but it is the same picture
    strided = frames_of(path=str(video), start=1, stop=8, stride=3)
    assert [f.index for f in strided] == [1, 4, 7]


def test_replay_video_errors(tmp_path: Path) -> None:
    video = write_video(tmp_path / "clip.avi", list(SCENE.frames(4)), fps=10.0)
    times = tmp_path / "t.txt"
    times.write_text("0\n1\n2\n")
    with pytest.raises(DataError, match=r"3 entries, but .*clip.avi has more frames"):
        frames_of(path=str(video), timestamps=str(times))
    with pytest.raises(DataError, match=r"platform.start: 6 is past the last of 4 video frames"):
        frames_of(path=str(video), start=6)
    junk = tmp_path / "junk.avi"
    junk.write_bytes(b"\x00" * 1000)
    with pytest.raises(DataError, match=r"junk.avi: (OpenCV cannot open|no readable frame)"):
        frames_of(path=str(junk))


def write_kitti(folder: Path, frames: list[Frame], *, times: bool = False) -> Path:
    write_pngs(folder / "image_0", frames)
    poses = [f.truth.T_world_cam[:3].reshape(-1) for f in frames if f.truth is not None]
    np.savetxt(folder / "poses.txt", np.array(poses), fmt="%.12e")
    cam = frames[0].camera
    P0 = [cam.fx, 0, cam.cx, 0, 0, cam.fy, cam.cy, 0, 0, 0, 1, 0]
    P1 = [*P0[:3], -cam.fx * 0.5, *P0[4:]]
    (folder / "calib.txt").write_text(" ".join(map(str, P0)) + "\n" + " ".join(map(str, P1)) + "\n")
    if times:
        (folder / "times.txt").write_text("".join(f"{f.t:.9f}\n" for f in frames))
    return folder


def test_replay_kitti_folder_gives_intrinsics_pose_and_angular_velocity(tmp_path: Path) -> None:
    scene = PlaneScene(width=160, height=120, fps=10.0, yaw_rate=0.5, v=2.0, seed=3)
    truth_frames = list(scene.frames(6))
    folder = write_kitti(tmp_path / "seq", truth_frames, times=True)
    platform = replay(path=str(folder), fps=999.0)  # times.txt wins over fps
    assert platform.source == "kitti"
    got = list(platform.frames())
    assert [f.t for f in got] == pytest.approx([i / 10 for i in range(6)])
    cam, true_cam = got[0].camera, truth_frames[0].camera
    assert (cam.fx, cam.fy, cam.cx, cam.cy) == pytest.approx(
        (true_cam.fx, true_cam.fy, true_cam.cx, true_cam.cy)
    )
    for f, truth in zip(got, truth_frames, strict=True):
        assert f.truth is not None and truth.truth is not None
        assert (f.truth.x, f.truth.y, f.truth.yaw) == pytest.approx(
            (truth.truth.x, truth.truth.y, truth.truth.yaw), abs=1e-9
        )
        # constant yaw rate: the pose difference gives exactly the camera's omega
        np.testing.assert_allclose(f.omega, scene.omega(), atol=1e-6)
        assert f.truth.v_forward == pytest.approx(2.0, rel=0.02)  # chord of the arc
        assert f.velocity is None  # velocity_from_poses is off by default
    # as odometry: the velocity over the flow's interval, in the camera's frame: the
    # chord of the arc, 2 m/s nearly along z, its x the half-angle of 0.05 rad
    moving = list(replay(path=str(folder), velocity_from_poses=True).frames())
    for f in moving[1:]:
        assert f.velocity is not None and f.truth is not None
        assert f.velocity[2] == pytest.approx(f.truth.v_forward, rel=1e-9)
        assert float(np.linalg.norm(f.velocity)) == pytest.approx(2.0, rel=0.01)
        assert abs(float(np.arctan2(f.velocity[0], f.velocity[2]))) == pytest.approx(
            0.025, rel=0.05
        )


def test_replay_kitti_count_and_calibration_errors(tmp_path: Path) -> None:
    folder = write_kitti(tmp_path / "seq", list(SCENE.frames(4)))
    lines = (folder / "poses.txt").read_text().splitlines()
    (folder / "poses.txt").write_text("\n".join(lines[:3]) + "\n")
    with pytest.raises(DataError, match=r"poses.txt: 3 entries for 4 images; counts must match"):
        replay(path=str(folder))
    (folder / "poses.txt").write_text("\n".join(lines) + "\n1 2 3\n")
    with pytest.raises(DataError, match=r"poses.txt:5: expected 12 numbers, got 3"):
        replay(path=str(folder))
    (folder / "poses.txt").write_text("\n".join(lines) + "\n")
    (folder / "calib.txt").write_text("P0: 1 0 2 0 0 1 2 0 0 0 1 0\nP1: 1 2 3\n")
    with pytest.raises(DataError, match=r"calib.txt:2: expected 12 numbers as on the first line"):
        replay(path=str(folder))


def test_replay_logs_the_commands_it_would_have_sent(tmp_path: Path) -> None:
    platform = replay(path=str(write_pngs(tmp_path / "img", list(SCENE.frames(2)))))
    platform.apply(Command(0.5, -0.25, "balance", "sense"))
    platform.apply(Command(0.0, 0.0, "blind", "act"))
    assert platform.commands == [(0, 0.5, -0.25), (1, 0.0, 0.0)]
    assert platform.metrics() == {"commands_logged": 2}
    assert platform.facts()["open_loop"] is True
    assert platform.facts()["frames_available"] == 2


def test_replay_real_kitti_sequence_writes_the_run_directory(
    shared_data: Path, tmp_path: Path
) -> None:
    out = tmp_path / "kitti"
    done = subprocess.run(
        [TAUFRAME, "run", "configs/replay_kitti.yaml", "--out", str(out), "--quiet"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    assert {"config.yaml", "frames.csv", "summary.json", "trajectory.png", "tau.png"} <= {
        p.name for p in out.iterdir()
    }
    with (out / "frames.csv").open() as fh:
        reader = csv.DictReader(fh)
        rows = list(reader)
        columns = reader.fieldnames or []
    assert len(rows) == len(list((shared_data / "kitti_turn_seq" / "image_0").glob("*.png"))) == 51
    tau_columns = [c for c in columns if c.startswith("tau_") and not c.startswith("tau_true_")]
    assert tau_columns == ["tau_fl", "tau_l", "tau_c", "tau_r", "tau_fr"]
    # the poses turn the car ~98 degrees to the RIGHT (it ends at camera x = +40 m), so
    # yaw (positive = left) ends near -98 degrees and y (positive = left) is negative
    assert float(rows[-1]["yaw"]) == pytest.approx(math.radians(-98), abs=math.radians(8))
    assert float(rows[-1]["y"]) == pytest.approx(-40.0, abs=1.0)
