"""The annotated video (tauframe.io.video, ``tauframe run --video``): a real MP4 that
OpenCV reads back, at the platform's frame rate, with the overlays drawn."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from tauframe.cli import main
from tauframe.config.model import load
from tauframe.core.pipeline import FrameResult, Pipeline
from tauframe.errors import UserError
from tauframe.extend.registry import Registry
from tauframe.io.video import VideoWriter

ROOT = Path(__file__).resolve().parents[2]
SMALL = ["platform.frames=12", "platform.width=320", "platform.height=240", "platform.fps=15"]


def _read(path: Path) -> tuple[list[np.ndarray], float]:
    cap = cv2.VideoCapture(str(path))
    frames = []
    while True:
        ok, img = cap.read()
        if not ok:
            break
        frames.append(img)
    fps = float(cap.get(cv2.CAP_PROP_FPS))
    cap.release()
    return frames, fps


def _coloured(img: np.ndarray) -> np.ndarray:
    """Pixels far from grey: only the overlays are coloured (the camera is grey)."""
    b, g, r = (img[..., i].astype(int) for i in range(3))
    return (np.maximum(np.maximum(abs(b - g), abs(g - r)), abs(b - r)) > 60).astype(np.uint8)


def test_video_writes_an_annotated_mp4(tmp_path: Path, registry: Registry) -> None:
    config = load(ROOT / "configs" / "demo.yaml", registry, SMALL)
    pipeline = Pipeline(config, registry)
    video = VideoWriter(tmp_path / "v.mp4")
    results: list[FrameResult] = []

    def listen(r: FrameResult) -> None:
        results.append(r)
        video(r)

    pipeline.run(listen)
    video.close()
    frames, fps = _read(tmp_path / "v.mp4")
    assert len(frames) == video.frames == 12
    assert fps == pytest.approx(15.0, rel=1e-3)  # the platform clock's rate
    assert frames[0].shape == (480, 640, 3)  # a 320 px camera is drawn at 2x
    # the ROI rectangles (yellow) sit where the layout puts them, in every frame
    roi = results[-1].regions[0]
    band = _coloured(frames[-1])[
        int(2 * roi.y0) : int(2 * roi.y1), int(2 * roi.x0) : int(2 * roi.x0) + 2
    ]
    assert band.mean() > 0.8
    # tracks and flow vectors (green) where the features are, none on a raw frame
    drawn = video.draw(results[-1])
    pts = np.round(results[-1].flow.points * 2).astype(int)
    hits = [_coloured(drawn)[y, x] for x, y in pts if 0 <= x < 640 and 0 <= y < 480]
    assert len(hits) > 50 and np.mean(hits) > 0.9
    raw = cv2.cvtColor(cv2.resize(results[-1].frame.image, (640, 480)), cv2.COLOR_GRAY2BGR)
    assert _coloured(raw).sum() == 0


def test_video_run_flag_and_bad_paths(tmp_path: Path) -> None:
    demo = str(ROOT / "configs" / "demo.yaml")
    sets = [a for s in SMALL for a in ("--set", s)]
    out, video = tmp_path / "run", tmp_path / "seen.mp4"
    assert (
        main(
            ["run", demo, *sets, "--out", str(out), "--quiet", "--no-plots", "--video", str(video)]
        )
        == 0
    )
    assert len(_read(video)[0]) == 12
    # a bad name fails before anything is written
    assert main(["run", demo, "--out", str(tmp_path / "r2"), "--video", "x.gif"]) == 2
    assert not (tmp_path / "r2").exists()
    with pytest.raises(UserError, match=r"--video .*nowhere/v.mp4: folder .* does not exist"):
        VideoWriter(tmp_path / "nowhere" / "v.mp4")
