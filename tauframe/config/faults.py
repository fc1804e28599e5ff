"""Config models of the injected faults (tauframe/core/faults.py).

Kept apart from settings.py, which re-exports them, so each module stays one topic.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from tauframe.config.base import Strict


class Window(Strict):
    """When a fault is active: seconds of the platform clock since the first frame."""

    start_s: float = Field(0.0, ge=0.0, description="active from this time")
    stop_s: float | None = Field(None, gt=0.0, description="active until this time; default: end")

    @model_validator(mode="after")
    def _ordered(self) -> Window:
        if self.stop_s is not None and self.stop_s <= self.start_s:
            raise ValueError(
                f"stop_s ({self.stop_s}) must be greater than start_s ({self.start_s})"
            )
        return self


class FrameDrop(Window):
    p: float = Field(ge=0.0, le=1.0, description="probability that a frame is lost")


class Duplicate(Window):
    """``stale``: the previous image arrives again with this frame's time (a driver
    re-sending its last buffer); ``repeat``: the same frame, time included, arrives
    twice (the tracker gives no flow for a frame not later than the last)."""

    p: float = Field(ge=0.0, le=1.0, description="probability that a frame is a duplicate")
    mode: Literal["stale", "repeat"] = "stale"


class Jitter(Window):
    """Gaussian timestamp noise, clipped to 45 % of the frame interval so that times
    stay strictly increasing (the tracker divides by their differences)."""

    std_s: float = Field(gt=0.0, description="standard deviation, s")


class Exposure(Window):
    """Brightness steps: x1 for ``period_s``, x``gain`` for ``period_s``, and so on."""

    gain: float = Field(gt=0.0, le=100.0, description="brightness factor of the stepped frames")
    period_s: float = Field(1.0, gt=0.0)


class Blur(Window):
    sigma_px: float = Field(gt=0.0, le=50.0, description="Gaussian blur, pixels")


class Noise(Window):
    std: float = Field(gt=0.0, le=255.0, description="Gaussian image noise, grey levels")


class Occlusion(Window):
    """A patch of constant grey over the image, normalised coordinates (0..1)."""

    x0: float = Field(0.4, ge=0.0, le=1.0)
    y0: float = Field(0.3, ge=0.0, le=1.0)
    x1: float = Field(0.6, ge=0.0, le=1.0)
    y1: float = Field(0.7, ge=0.0, le=1.0)
    value: int = Field(0, ge=0, le=255)

    @model_validator(mode="after")
    def _area(self) -> Occlusion:
        if not (self.x0 < self.x1 and self.y0 < self.y1):
            raise ValueError(
                f"patch needs x0 < x1 and y0 < y1 (got x {self.x0}..{self.x1},"
                f" y {self.y0}..{self.y1})"
            )
        return self


class Blank(Window):
    p: float = Field(1.0, ge=0.0, le=1.0, description="probability that a frame is blank")
    value: int = Field(0, ge=0, le=255, description="grey level; 0 is a black frame")


class Stall(Strict):
    """No frames at all for ``duration_s`` from ``start_s`` (a dead camera driver)."""

    start_s: float = Field(1.0, ge=0.0)
    duration_s: float = Field(gt=0.0)


class FlowCorruption(Window):
    """A fraction of the tracked points come back from the flow stage as NaN or inf
    while marked valid: a flow stage's bug the core must survive."""

    p: float = Field(gt=0.0, le=1.0, description="fraction of the points corrupted")
    value: Literal["nan", "inf", "both"] = "both"


class FaultsConfig(Strict):
    """Faults injected between the platform and the pipeline (default: none).

    Seeded from the pipeline's ``seed``; each fault draws from its own stream, so
    adding one fault does not change where another strikes. While frames are
    swallowed (stall, drops) the pipeline sends no command, so the injector sends a
    zero command (law ``watchdog``) once no frame has been passed on for
    ``watchdog_s`` of platform time, at every swallowed frame until frames return.
    """

    drop: FrameDrop | None = None
    duplicate: Duplicate | None = None
    jitter: Jitter | None = None
    exposure: Exposure | None = None
    blur: Blur | None = None
    noise: Noise | None = None
    occlusion: Occlusion | None = None
    blank: Blank | None = None
    stall: Stall | None = None
    flow: FlowCorruption | None = None
    watchdog_s: float = Field(0.5, gt=0.0, description="no frame passed on for this long: stop")

    @property
    def active(self) -> bool:
        return any(getattr(self, name) is not None for name in FAULT_NAMES)


#: the faults, in the order they are applied to a frame
FAULT_NAMES = (
    "stall",
    "drop",
    "duplicate",
    "jitter",
    "exposure",
    "blur",
    "noise",
    "occlusion",
    "blank",
    "flow",
)
