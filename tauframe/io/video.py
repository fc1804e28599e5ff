"""``tauframe run --video FILE.mp4``: an annotated video of what the robot saw.

The reference code showed a live window of the tracked features, their flow and
the ROI taus; a robot or a CI machine has no display, so this writes the same view
to a file instead. It is a listener like the run log (``__call__(FrameResult)``,
``close()``): it sees what the pipeline computed and draws it on the frame, it
computes nothing of its own. Per frame: the tracks with their flow vectors
(scaled by ``flow_scale`` so a pixel of motion is visible), each ROI's rectangle
with its tau (``–`` when it had too few features), the phase, law, environment
class and command. The frame rate is the platform clock's (from the first two
frames), so the video plays in real time.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from tauframe.core.pipeline import FrameResult
from tauframe.errors import UserError

#: container suffix -> fourcc that opencv-python-headless can write without ffmpeg
FOURCC = {".mp4": "mp4v", ".avi": "MJPG"}
GREEN, YELLOW, CYAN, WHITE, GREY = (
    (80, 220, 80),
    (0, 220, 255),
    (255, 220, 0),
    (255, 255, 255),
    (150, 150, 150),
)


def check_path(path: Path, force: bool = False) -> Path:
    """The video path, checked before the run starts (a typo must not cost the run).
    An existing file is kept unless ``force`` (``--force``), as ``--out`` and
    ``--record`` keep theirs: a second run must not silently replace the first's."""
    if path.suffix.lower() not in FOURCC:
        raise UserError(f"--video {path}: expected a .mp4 (or .avi) file name")
    if not path.parent.is_dir():
        raise UserError(f"--video {path}: folder {path.parent} does not exist")
    if path.is_dir():
        raise UserError(f"--video {path}: is a directory; expected a file name")
    if path.exists() and not force:
        raise UserError(f"--video {path}: exists already (use --force to overwrite it)")
    return path


class VideoWriter:
    """Draws each FrameResult and appends it to the video; ``scale`` enlarges small
    simulator images (320x240) so the text stays legible."""

    def __init__(
        self,
        path: Path | str,
        scale: int | None = None,
        flow_scale: float = 4.0,
        force: bool = False,
    ):
        self.path = check_path(Path(path), force)
        self.scale = scale
        self.flow_scale = flow_scale
        self.frames = 0
        self._writer: Any = None
        self._first: tuple[float, np.ndarray] | None = None

    def __call__(self, r: FrameResult) -> None:
        image = self.draw(r)
        if self._writer is None:
            if self._first is None:  # the frame rate needs a second frame
                self._first = (r.frame.t, image)
                return
            t0, first = self._first
            dt = r.frame.t - t0
            self._open(1.0 / dt if dt > 0 else 10.0, first)
        self._writer.write(image)
        self.frames += 1

    def _open(self, fps: float, first: np.ndarray) -> None:
        h, w = first.shape[:2]
        fourcc = cv2.VideoWriter_fourcc(*FOURCC[self.path.suffix.lower()])
        self._writer = cv2.VideoWriter(str(self.path), fourcc, float(fps), (w, h))
        if not self._writer.isOpened():
            raise UserError(f"--video {self.path}: OpenCV cannot write this file")
        self._writer.write(first)
        self.frames += 1
        self._first = None

    def close(self) -> None:
        """Finish the file; a one-frame run still gets a (one-frame) video."""
        if self._writer is None and self._first is not None:
            self._open(10.0, self._first[1])
        if self._writer is not None:
            self._writer.release()
            self._writer = None

    def draw(self, r: FrameResult) -> np.ndarray:
        """The annotated BGR image of one frame."""
        img = r.frame.image
        s = self.scale or max(1, math.ceil(640 / img.shape[1]))
        out = cv2.cvtColor(img, cv2.COLOR_GRAY2BGR) if img.ndim == 2 else img.copy()
        if s > 1:
            out = cv2.resize(out, None, fx=s, fy=s, interpolation=cv2.INTER_NEAREST)
        flow = r.flow
        with_tau = set(r.tau.ids.tolist())
        for i in range(len(flow)):
            p0, p1 = flow.points0[i] * s, flow.points[i] * s
            tip = p1 + (p1 - p0) * (self.flow_scale - 1.0)
            colour = GREEN if int(flow.ids[i]) in with_tau else GREY
            cv2.line(out, _pt(p1), _pt(tip), colour, 1, cv2.LINE_AA)
            cv2.circle(out, _pt(p1), 2, colour, -1, cv2.LINE_AA)
        for roi in r.regions:
            reading = r.readings.get(roi.name)
            value = reading.value if reading is not None else None
            cv2.rectangle(
                out, _pt((roi.x0 * s, roi.y0 * s)), _pt((roi.x1 * s - 1, roi.y1 * s - 1)), YELLOW, 1
            )
            text = f"{roi.name} {value:.2f}s" if value is not None else f"{roi.name} -"
            _text(out, text, (int(roi.x0 * s) + 3, int(roi.y1 * s) - 6), YELLOW)
        cmd = r.decision.command
        _text(
            out, f"t {r.frame.t:6.2f} s  frame {r.frame.index}  tracks {r.n_tracks}", (6, 18), WHITE
        )
        _text(out, f"{cmd.phase}  law {cmd.law}  env {r.decision.env}", (6, 38), CYAN)
        _text(out, f"v {cmd.v:.2f} m/s  u {cmd.u:+.2f} rad/s", (6, 58), CYAN)
        return out


def _pt(p: Any) -> tuple[int, int]:
    return round(float(p[0])), round(float(p[1]))


def _text(img: np.ndarray, text: str, org: tuple[int, int], colour: tuple[int, int, int]) -> None:
    """Text with a dark outline, legible on bright and dark walls alike. The outline
    is the same text shifted by a pixel, not a thicker stroke: Hershey glyphs advance
    by their thickness, so a thick copy drifts away from the thin one along the line."""
    x, y = org
    for dx, dy in ((-1, 0), (1, 0), (0, -1), (0, 1)):
        cv2.putText(
            img, text, (x + dx, y + dy), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 1, cv2.LINE_AA
        )
    cv2.putText(img, text, org, cv2.FONT_HERSHEY_SIMPLEX, 0.5, colour, 1, cv2.LINE_AA)
