"""Recordings whose text is not text (issue 14, item 7), garbage bag metadata, and
an image libpng complains about: one line naming the file (and line), exit 2,
through ``tauframe run`` and ``tauframe eval-tau``; never a traceback, and never a
decoder's own stderr line before tauframe's."""

from __future__ import annotations

import math
import re
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

from tauframe.core.synthetic import PlaneScene
from tauframe.errors import DataError
from tauframe.io.datafiles import read_numbers, read_poses, read_times

TAUFRAME = str(Path(sys.executable).with_name("tauframe"))
SCENE = PlaneScene(width=160, height=120, hfov_rad=math.radians(70.0), fps=30.0, v=1.0, seed=2)
BAD = b"\xff\xfe\x80"


def kitti(folder: Path, n: int = 6) -> Path:
    """A KITTI-style folder: image_0/, poses.txt, times.txt, calib.txt."""
    frames = list(SCENE.frames(n))
    (folder / "image_0").mkdir(parents=True)
    for f in frames:
        assert cv2.imwrite(str(folder / "image_0" / f"{f.index:06d}.png"), f.image)
    poses = [f.truth.T_world_cam[:3].reshape(-1) for f in frames if f.truth is not None]
    np.savetxt(folder / "poses.txt", np.array(poses), fmt="%.12e")
    np.savetxt(folder / "times.txt", np.array([f.t for f in frames]), fmt="%.6f")
    cam = frames[0].camera
    P = f"{cam.fx} 0 {cam.cx} 0 0 {cam.fy} {cam.cy} 0 0 0 1 0"
    (folder / "calib.txt").write_text(f"P0: {P}\nP1: {P}\n")
    return folder


def corrupt(path: Path, line: int) -> None:
    """Non-UTF-8 bytes at the start of ``line`` (1-based)."""
    lines = path.read_bytes().splitlines(keepends=True)
    lines[line - 1] = BAD + lines[line - 1]
    path.write_bytes(b"".join(lines))


def one_line(argv: list[str]) -> str:
    done = subprocess.run([TAUFRAME, *argv], capture_output=True, text=True, timeout=120)
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr, done.stderr
    (line,) = done.stderr.strip().splitlines()
    assert line.startswith("tauframe: error: "), line
    return line


@pytest.mark.parametrize("name", ["calib.txt", "poses.txt", "times.txt"])
def test_non_utf8_recording_files_name_file_and_line(tmp_path: Path, name: str) -> None:
    folder = kitti(tmp_path / "seq")
    corrupt(folder / name, 2)
    with pytest.raises(DataError, match=rf"{name}:2: not UTF-8 text \(byte 0xff"):
        read_numbers(folder / name, None)
    cfg = tmp_path / "r.yaml"
    cfg.write_text(f"platform: {{type: replay, path: {folder}}}\n")
    line = one_line(["run", str(cfg), "--out", str(tmp_path / "out"), "--quiet", "--no-plots"])
    assert f"{folder / name}:2: not UTF-8 text" in line, line
    line = one_line(["eval-tau", str(folder), "--max-frames", "4"])
    assert f"{folder / name}:2: not UTF-8 text" in line, line


def test_non_utf8_times_and_poses_readers(tmp_path: Path) -> None:
    path = tmp_path / "t.txt"
    path.write_bytes(b"0.0\n0.1\n" + BAD + b"0.2\n")
    with pytest.raises(DataError, match=r"t.txt:3: not UTF-8"):
        read_times(path)
    with pytest.raises(DataError, match=r"t.txt:3: not UTF-8"):
        read_poses(path)


def test_a_png_libpng_rejects_is_one_line_with_its_words(tmp_path: Path) -> None:
    folder = kitti(tmp_path / "seq")
    png = folder / "image_0" / "000002.png"
    data = bytearray(png.read_bytes())
    data[200:260] = bytes(60)  # zeroed inside the image data: a CRC error
    png.write_bytes(bytes(data))
    cfg = tmp_path / "r.yaml"
    cfg.write_text(f"platform: {{type: replay, path: {folder}}}\n")
    line = one_line(["run", str(cfg), "--out", str(tmp_path / "out"), "--quiet", "--no-plots"])
    assert f"{png}: frame 2: cannot read this image" in line, line
    assert "libpng" in line, line  # the decoder's reason is in tauframe's line, not before it


@pytest.fixture
def bag(tmp_path: Path) -> Path:
    pytest.importorskip("rosbags")
    from tauframe.cli import main

    path = tmp_path / "bag"
    demo = str(Path(__file__).resolve().parents[2] / "configs" / "demo.yaml")
    run = ["run", demo, "--max-frames", "3", "--quiet", "--no-plots", "--record", str(path)]
    assert main([*run, "--out", str(tmp_path / "rec")]) == 0
    return path


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        (None, r"metadata.yaml:\d+: not UTF-8 text \(byte 0xff"),  # bytes appended
        (b"\xff\xfe\x80\x81", r"metadata.yaml:1: not UTF-8 text"),
        (b"just: [garbage\n", r"metadata.yaml:2: not valid YAML \(expected ',' or ']'"),
        (b"garbage\n", r"metadata.yaml: expected rosbag2 metadata .*got 'garbage'"),
        (b"rosbag2_bagfile_information: 5\n", r"expected rosbag2 metadata"),
        (b"rosbag2_bagfile_information: {}\n", r"cannot read the bag, truncated or corrupt\?"),
    ],
)
def test_garbage_bag_metadata_is_one_line(
    bag: Path, tmp_path: Path, text: bytes | None, expected: str
) -> None:
    meta = bag / "metadata.yaml"
    meta.write_bytes(meta.read_bytes() + BAD if text is None else text)
    cfg = tmp_path / "b.yaml"
    cfg.write_text(f"platform: {{type: rosbag, path: {bag}}}\n")
    line = one_line(["run", str(cfg), "--out", str(tmp_path / "out"), "--quiet", "--no-plots"])
    assert re.search(expected, line), line
