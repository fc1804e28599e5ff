"""Injected faults: a platform and a flow stage that misbehave on purpose.

The pipeline's ``faults:`` section (``tauframe.config.settings.FaultsConfig``) wraps the
real platform in :class:`FaultyPlatform`, which transforms its frame stream
(drops, duplicates, timestamp jitter, exposure steps, blur, noise, an occluding
patch, blank frames, a stalled camera), and the real flow stage in
:class:`FaultyFlow`, which corrupts tracked points with NaN or inf. Both are plain
stages to the rest of the pipeline, so the loop in ``Pipeline.run`` does not know
faults exist, and every platform and flow stage can be tested under them.

The platform wrapper is also a command watchdog. While it swallows frames the
pipeline sends no command, and a real robot would keep executing the last one; so
once no frame has been passed on for ``watchdog_s`` of platform time it sends a
zero command (law ``watchdog``) itself, at every swallowed frame until frames flow
again. It stops one frame early rather than one late: at the swallowed frame after
which the next frame (one frame interval on) would be past the timeout, so the old
command drives the robot for at most ``watchdog_s``.

Randomness comes from the pipeline's ``seed``, one stream per fault, so adding a
fault does not move where another strikes. Times are relative to the first frame
(a recording that starts at t = 100 s has its faults where a simulation has them).
"""

from __future__ import annotations

import dataclasses
import math
from collections import Counter
from collections.abc import Iterator, Mapping
from types import TracebackType
from typing import Any, ClassVar, TypeVar

import cv2
import numpy as np
from pydantic import BaseModel

from tauframe.config.settings import FAULT_NAMES, FaultsConfig, Window
from tauframe.core.stages import FlowEstimator, Platform
from tauframe.core.types import BoolArray, Command, FloatArray, Frame, Image

#: summary.json's name for what each fault counts (frames, except where noted)
COUNT_NAMES = {
    "stall": "stalled",
    "drop": "dropped",
    "duplicate": "duplicated",
    "jitter": "jittered",
    "exposure": "exposure_stepped",
    "blur": "blurred",
    "noise": "noised",
    "occlusion": "occluded",
    "blank": "blanked",
    "flow": "flow_frames_corrupted",
}


W = TypeVar("W", bound=Window)


def on(window: W | None, t: float) -> W | None:
    """The fault's config while it is active at ``t``, else None."""
    if window is None or t < window.start_s or (window.stop_s is not None and t >= window.stop_s):
        return None
    return window


class Faults:
    """The fault state of one run: its config, random streams, counts and clock.

    Shared by the two wrappers, so that the flow stage knows the time of the frame
    it is tracking into and all counts end up in one ``faults`` entry of
    summary.json.
    """

    def __init__(self, config: FaultsConfig, seed: int) -> None:
        self.config = config
        self.rng = {
            name: np.random.default_rng([seed, 7919, i]) for i, name in enumerate(FAULT_NAMES)
        }
        self.counts: Counter[str] = Counter()
        self.t = 0.0  # the current frame's time since the first frame
        self._t0: float | None = None
        self._last_raw: float | None = None  # time of the platform's previous frame
        self.interval = 0.0  # from it to the current one
        self._last_out = -math.inf  # the last time passed on (jittered)
        self._last_passed: float | None = None  # platform time of the last frame passed on
        self._prev_image: Image | None = None

    @property
    def active(self) -> bool:
        return self.config.active

    def wrap_platform(self, platform: Platform) -> Platform:
        return FaultyPlatform(platform, self) if self.active else platform

    def wrap_flow(self, flow: FlowEstimator) -> FlowEstimator:
        return FaultyFlow(flow, self) if self.config.flow is not None else flow

    def metrics(self) -> dict[str, int]:
        """Every configured fault's count (0 when it never struck) and the watchdog's."""
        c = self.config
        out = {COUNT_NAMES[n]: self.counts[COUNT_NAMES[n]] for n in FAULT_NAMES if getattr(c, n)}
        if c.flow is not None:
            out["flow_points_corrupted"] = self.counts["flow_points_corrupted"]
        for key in ("frames_in", "frames_out", "watchdog_stops"):
            out[key] = self.counts[key]
        return out

    # -- the frame stream -------------------------------------------------------------
    def transform(self, frame: Frame) -> list[Frame]:
        """What becomes of one platform frame: nothing, itself changed, or two frames."""
        c = self.config
        self.counts["frames_in"] += 1
        if self._t0 is None:
            self._t0 = frame.t
        t = frame.t - self._t0
        interval = frame.t - self._last_raw if self._last_raw is not None else 0.0
        self._last_raw, self.interval = frame.t, interval
        stall = c.stall
        if stall is not None and stall.start_s <= t < stall.start_s + stall.duration_s:
            return self._swallow("stall")
        if (drop := on(c.drop, t)) is not None and self._draw("drop") < drop.p:
            return self._swallow("drop")
        self.t = t
        out = [frame]
        dup = on(c.duplicate, t)
        if dup is not None and self._prev_image is not None and self._draw("duplicate") < dup.p:
            self.counts["duplicated"] += 1
            out = [frame, frame] if dup.mode == "repeat" else [self._stale(frame)]
        self._prev_image = frame.image
        first = self._jitter(out[0], t, interval)
        out = [first] + [dataclasses.replace(f, t=first.t) for f in out[1:]]
        self.counts["frames_out"] += len(out)
        self._last_passed = frame.t
        return [dataclasses.replace(f, image=self._image(f.image, t)) for f in out]

    def _draw(self, name: str) -> float:
        return float(self.rng[name].random())

    def _swallow(self, name: str) -> list[Frame]:
        self.counts[COUNT_NAMES[name]] += 1
        return []

    def _stale(self, frame: Frame) -> Frame:
        assert self._prev_image is not None
        if self._prev_image.shape != frame.image.shape:
            return frame
        return dataclasses.replace(frame, image=self._prev_image)

    def _jitter(self, frame: Frame, t: float, interval: float) -> Frame:
        """Timestamp noise, clipped to 45 % of the interval and then kept at least 10 %
        of the interval after the last time passed on: strictly increasing."""
        j = on(self.config.jitter, t)
        if j is None or interval <= 0:
            self._last_out = max(self._last_out, frame.t)
            return frame
        bound = 0.45 * interval
        e = float(np.clip(self.rng["jitter"].normal(0.0, j.std_s), -bound, bound))
        new_t = max(frame.t + e, self._last_out + 0.1 * interval)
        self._last_out = new_t
        self.counts["jittered"] += 1
        return dataclasses.replace(frame, t=new_t)

    def _image(self, image: Image, t: float) -> Image:
        c = self.config
        out: Any = image
        e = on(c.exposure, t)
        if e is not None and int((t - e.start_s) // e.period_s) % 2 == 1:
            out = np.clip(np.rint(out.astype(np.float32) * e.gain), 0, 255).astype(np.uint8)
            self.counts["exposure_stepped"] += 1
        if (blur := on(c.blur, t)) is not None:
            out = cv2.GaussianBlur(out, (0, 0), blur.sigma_px)
            self.counts["blurred"] += 1
        if (n := on(c.noise, t)) is not None:
            noise = self.rng["noise"].normal(0.0, n.std, out.shape)
            out = np.clip(np.rint(out + noise), 0, 255).astype(np.uint8)
            self.counts["noised"] += 1
        if (o := on(c.occlusion, t)) is not None:
            h, w = out.shape[:2]
            out = out.copy()
            out[round(o.y0 * h) : round(o.y1 * h), round(o.x0 * w) : round(o.x1 * w)] = o.value
            self.counts["occluded"] += 1
        if (b := on(c.blank, t)) is not None and self._draw("blank") < b.p:
            out = np.full_like(out, b.value)
            self.counts["blanked"] += 1
        image_out: Image = np.ascontiguousarray(out, dtype=np.uint8)
        return image_out

    # -- the watchdog -----------------------------------------------------------------
    def overdue(self, raw_t: float) -> bool:
        """Whether a swallowed frame at ``raw_t`` must stop the robot: by the next frame
        (one frame interval on) no frame would have been passed on for ``watchdog_s``."""
        last = self._last_passed if self._last_passed is not None else self._t0
        if last is None:
            return False
        return raw_t + max(self.interval, 0.0) - last >= self.config.watchdog_s - 1e-9


class FaultyPlatform:
    """The real platform behind the injected faults; everything else is forwarded."""

    name: ClassVar[str] = "faults"
    Config: ClassVar[type[BaseModel]] = FaultsConfig

    def __init__(self, inner: Platform, faults: Faults) -> None:
        self.inner = inner
        self.faults = faults
        self._entered: Platform = inner

    def __getattr__(self, name: str) -> Any:
        """Attributes a platform may have beyond the protocol (``total_frames``, ...)."""
        if name.startswith("__") or name in ("inner", "faults", "_entered"):
            raise AttributeError(name)
        return getattr(self.inner, name)

    def __enter__(self) -> FaultyPlatform:
        self._entered = self.inner.__enter__()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.inner.__exit__(exc_type, exc, tb)

    def frames(self) -> Iterator[Frame]:
        faults = self.faults
        for frame in self._entered.frames():
            out = faults.transform(frame)
            if not out and faults.overdue(frame.t):
                self._entered.apply(Command(0.0, 0.0, "watchdog", "watchdog"))
                faults.counts["watchdog_stops"] += 1
            yield from out

    def apply(self, command: Command) -> None:
        self._entered.apply(command)

    def facts(self) -> Mapping[str, Any]:
        return self.inner.facts()

    def metrics(self) -> Mapping[str, Any]:
        return {**self.inner.metrics(), "faults": self.faults.metrics()}


class FaultyFlow:
    """The real flow stage, with a fraction of its points replaced by NaN or inf and
    still marked valid."""

    name: ClassVar[str] = "faults"
    Config: ClassVar[type[BaseModel]] = FaultsConfig

    def __init__(self, inner: FlowEstimator, faults: Faults) -> None:
        self.inner = inner
        self.faults = faults
        # errors about the stage (the tracker's shape check) name the real one
        self.__dict__["name"] = getattr(inner, "name", "flow")

    def track(self, prev: Image, image: Image, points: FloatArray) -> tuple[FloatArray, BoolArray]:
        moved, valid = self.inner.track(prev, image, points)
        f = on(self.faults.config.flow, self.faults.t)
        if f is None or len(points) == 0:
            return moved, valid
        rng = self.faults.rng["flow"]
        new: FloatArray = np.array(moved, dtype=np.float64, copy=True)
        ok: BoolArray = np.array(valid, dtype=bool, copy=True)
        if new.shape != (len(points), 2) or ok.shape != (len(points),):
            return moved, valid  # the tracker reports a malformed stage itself
        hit = rng.random(len(points)) < f.p
        n = int(hit.sum())
        if n:
            choices = {"nan": [math.nan], "inf": [math.inf, -math.inf]}
            pool = choices.get(f.value, [math.nan, math.inf, -math.inf])
            new[hit] = rng.choice(pool, size=(n, 2))
            ok[hit] = True
            self.faults.counts["flow_frames_corrupted"] += 1
            self.faults.counts["flow_points_corrupted"] += n
        return new, ok
