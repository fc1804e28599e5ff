"""Damaged frames in the middle of a video keep later frames' times (issue 14,
item 4): an MJPEG .avi written by cv2.VideoWriter with 200 kB zeroed in the middle.
FFmpeg resynchronises on the next intact chunk and OpenCV numbers it as if nothing
were missing; the AVI's own index says which frames are gone."""

from __future__ import annotations

import logging
import math
from pathlib import Path

import cv2
import numpy as np
import pytest
from tauframe.plugins.platforms.avi_index import read_avi_index
from tauframe.plugins.platforms.replay import ReplayConfig, ReplayPlatform

from tauframe.core.synthetic import PlaneScene
from tauframe.errors import DataError

FPS = 10.0
N = 60


@pytest.fixture(scope="module")
def originals() -> list[np.ndarray]:
    scene = PlaneScene(
        width=320, height=240, hfov_rad=math.radians(70), fps=FPS, seed=4, noise_std=20
    )
    return [f.image for f in scene.frames(N)]


def write_avi(path: Path, images: list[np.ndarray]) -> Path:
    h, w = images[0].shape
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), FPS, (w, h))
    if not writer.isOpened():
        pytest.skip("OpenCV cannot write MJPEG here")
    for image in images:
        writer.write(cv2.cvtColor(image, cv2.COLOR_GRAY2BGR))
    writer.release()
    return path


@pytest.fixture
def damaged(tmp_path: Path, originals: list[np.ndarray]) -> Path:
    data = bytearray(write_avi(tmp_path / "clip.avi", originals).read_bytes())
    assert len(data) > 1_000_000  # ~32 kB a frame: 200 kB is ~6 frames
    middle = len(data) // 2
    data[middle : middle + 200_000] = bytes(200_000)
    bad = tmp_path / "bad.avi"
    bad.write_bytes(bytes(data))
    return bad


def nearest(image: np.ndarray, originals: list[np.ndarray]) -> int:
    diffs = [np.abs(image.astype(int) - o.astype(int)).mean() for o in originals]
    return int(np.argmin(diffs))


def test_replay_video_gap_keeps_later_times_and_names_the_frames(
    damaged: Path, originals: list[np.ndarray], caplog: pytest.LogCaptureFixture
) -> None:
    platform = ReplayPlatform(ReplayConfig(path=str(damaged), on_bad_frame="skip"))
    with caplog.at_level(logging.WARNING):
        got = list(platform.frames())
    indices = [f.index for f in got]
    missing = sorted(set(range(N)) - set(indices))
    assert 5 <= len(missing) <= 8 and missing == list(range(missing[0], missing[-1] + 1))
    assert missing[0] >= 20 and missing[-1] < 40 and indices[-1] == N - 1
    # each frame is the one its index says, and its time is index / fps
    for f in got:
        assert nearest(f.image, originals) == f.index
    assert [f.t for f in got] == pytest.approx([i / FPS for i in indices])
    assert platform.metrics()["frames_skipped"] == len(missing)
    named = [r.getMessage() for r in caplog.records if "cannot decode this frame" in r.getMessage()]
    assert [int(m.split("frame ")[1].split(":")[0]) for m in named] == missing


def test_replay_video_gap_is_an_error_naming_its_first_frame(damaged: Path) -> None:
    first = min(read_avi_index(damaged).lost | read_avi_index(damaged).damaged)  # type: ignore[union-attr]
    with pytest.raises(DataError, match=rf"bad.avi: frame {first}: cannot decode this frame"):
        list(ReplayPlatform(ReplayConfig(path=str(damaged))).frames())


def test_avi_index_of_a_whole_file_and_of_other_files(
    tmp_path: Path, originals: list[np.ndarray]
) -> None:
    whole = read_avi_index(write_avi(tmp_path / "ok.avi", originals[:5]))
    assert whole is not None and whole.frames == 5 and not whole.lost and not whole.damaged
    (tmp_path / "x.avi").write_bytes(b"RIFF\0\0\0\0AVI junk")
    assert read_avi_index(tmp_path / "x.avi") is None
    assert read_avi_index(tmp_path / "missing.avi") is None
