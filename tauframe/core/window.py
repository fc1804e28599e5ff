"""A sliding window of ROI readings for continuous control.

Why: under sense/act a decision is taken from the average of a sense window's
frames, so one frame's outlier (a few features near the focus of expansion reading
0.6 s in the central ROI) does not turn the robot. Continuous control decides on
every frame; with ``supervisor.sense_act.window_s`` it decides on the per-ROI
median of the readings of the last ``window_s`` seconds instead, which is only
sound when those readings carry no rotation (derotated, or from a stabilised
camera, docs/gaze.md): the median then follows the robot with a lag of half the
window and ignores up to half the frames being wrong.

``min_fraction`` (``supervisor.sense_act.min_fraction``, as for a sense window): a
ROI's median needs a reading in at least that fraction of the window's frames. The
central ROI of a stabilised camera looks at the focus of expansion, where a sparse
wall gives a few features in one frame of six; their median is then that one
frame's value (0.6 s where the truth is 40 s, navigate_gaze.yaml's straight
corridor, seed 2: classified a turn 0.9 s after the start, collided at 4.2 s).
"""

from __future__ import annotations

from collections import deque

from tauframe.core.classify import average_readings
from tauframe.core.types import Readings


class ReadingWindow:
    def __init__(self, window_s: float, min_fraction: float = 0.0) -> None:
        self.window_s = window_s
        self.min_fraction = min_fraction
        self._frames: deque[tuple[float, Readings]] = deque()

    def add(self, t: float, readings: Readings) -> Readings:
        """This frame's readings joined to the window: the per-ROI median of the usable
        values (None if fewer than ``min_fraction`` of the window's frames have one) and
        the median feature count."""
        if self.window_s <= 0.0:
            return readings
        self._frames.append((t, readings))
        while self._frames and self._frames[0][0] < t - self.window_s - 1e-9:
            self._frames.popleft()
        return average_readings(
            [r for _, r in self._frames], "median", self.min_fraction, counts="median"
        )
