"""Decoding a recorded video for the replay, each frame under its recorded number.

OpenCV's decoder numbers what it delivers, not what was recorded: it skips a lost
AVI chunk silently, a failed read may be a damaged frame or the end of the file,
and a container's frame count is only its claim. :class:`VideoReader` keeps the
recorded numbering (with an AVI's own index, :mod:`.avi_index`, lost frames are
counted where they were), tells a damaged frame that a later one follows from the
end of the file, and says afterwards whether the video ended well before its
claimed count (:meth:`VideoReader.truncation`). What to do about a bad frame — an
error or a counted skip — is the replay's choice, passed in as ``bad``.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import cv2

from tauframe.core.types import Image
from tauframe.errors import DataError

from .avi_index import AviIndex, read_avi_index

#: a video's frame count is the container's claim; give up after this many
#: undecodable frames in a row rather than trust a count that may be wrong
MAX_VIDEO_FAILURES = 30


class VideoReader:
    """One open video file (from :func:`open_video`).

    ``fps`` is the container's frame rate (the fallback when it has none),
    ``claimed`` the number of frames the file says it has (its AVI index's count
    where there is one; <= 0: unknown), and after :meth:`frames` ``end`` is how
    many leading frames were there: decoded, or damaged but followed by a decoded
    one.
    """

    def __init__(self, path: Path, cap: Any, fallback_fps: float) -> None:
        self.path = path
        self._cap = cap
        fps = cap.get(cv2.CAP_PROP_FPS)
        self.fps = fps if math.isfinite(fps) and fps > 0 else fallback_fps
        # an AVI's index says which frames are really there: the decoder skips lost
        # chunks silently and would number every later frame too low
        self._index = read_avi_index(path)
        claimed = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))  # the container's word; <= 0: unknown
        self.claimed = self._index.frames if self._index is not None else claimed
        self.end = 0

    def frames(
        self, stop: int | None, selected: Callable[[int], bool], bad: Callable[[str], None]
    ) -> Iterator[tuple[int, Image]]:
        """``(number, grey image)`` of every decodable frame that ``selected`` keeps,
        up to ``stop`` (exclusive). A selected frame that cannot be decoded (or that
        the AVI index lost or found damaged) is passed to ``bad`` once a later frame
        decodes, since only then is it damage rather than the end of the file."""
        index = self._index
        failed: list[int] = []  # undecodable frames since the last good one
        i = -1
        reads = 0
        while (stop is None or i + 1 < stop) and len(failed) < MAX_VIDEO_FAILURES:
            ok, bgr = self._cap.read()
            position = video_position(index, reads)
            failed += range(i + 1, position)  # lost chunks (an AVI index's word)
            i, reads = position, reads + 1
            ok = ok and not (index is not None and i in index.damaged)
            if not ok:
                if i >= self.claimed:
                    break
                failed.append(i)
                continue
            for k in failed:  # a later frame decoded: these were damaged, not the end
                if selected(k):
                    bad(f"{self.path}: frame {k}: cannot decode this frame (corrupt?)")
            failed, self.end = [], i + 1
            if selected(i):
                yield i, cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY) if bgr.ndim == 3 else bgr

    def truncation(
        self, stop: int | None, selected: Callable[[int], bool]
    ) -> tuple[str, int] | None:
        """A video that ends well before the frame count its container claims (some
        containers estimate the count, hence the 1 % tolerance): the problem and how
        many selected frames it lost, or None when it did not."""
        claimed, end = self.claimed, self.end
        last = min(claimed, stop or claimed)
        missing = [k for k in range(end, last) if selected(k)]
        if claimed - end <= max(1, claimed // 100) or not missing:
            return None
        problem = (
            f"{self.path}: frame {end}: the video ends here but claims {claimed} frames"
            " (truncated or corrupt?)"
        )
        return problem, len(missing)


@contextmanager
def open_video(path: Path, fallback_fps: float) -> Iterator[VideoReader]:
    """The video open for reading, released on the way out (a replay stopped early
    included); a file OpenCV cannot open is a one-line DataError."""
    # FFmpeg reports each damaged packet on stderr; the replay reports bad frames itself
    os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")
    cap = cv2.VideoCapture(str(path))
    try:
        if not cap.isOpened():
            raise DataError(f"platform.path: {path}: OpenCV cannot open this video")
        yield VideoReader(path, cap, fallback_fps)
    finally:
        cap.release()


def video_position(index: AviIndex | None, n: int) -> int:
    """The frame number of the decoder's ``n``-th read: n itself, or with an AVI
    index the n-th frame whose chunk is there (after them, counting on)."""
    if index is None:
        return n
    if n < len(index.readable):
        return index.readable[n]
    return index.frames + n - len(index.readable)
