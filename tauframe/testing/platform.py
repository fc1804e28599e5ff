"""The conformance check of a platform: a short run, driven as the pipeline drives
it, and a failing one.

A platform is the one stage with a lifecycle (``with platform:``), so its check is
about order and the way out — frames, each followed by ``apply``, then
``__exit__``, which must let an error raised in the run through — rather than a
known answer.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from pydantic import BaseModel

from tauframe.core.types import Command, Frame

from .harness import build, call, describe, fail


class _Probe(Exception):
    """Raised inside a run to see that the platform's ``__exit__`` lets an error through."""


def _check_frame(where: str, n: int, frame: Any, last: Frame | None) -> None:
    """A Frame; a 2-D uint8 image of its camera's size and of the first frame's size;
    a finite time after the last frame's."""
    if not isinstance(frame, Frame):
        fail(where, f"frames() yielded {type(frame).__name__}; expected Frame")
    image, cam = frame.image, frame.camera
    if not (isinstance(image, np.ndarray) and image.dtype == np.uint8 and image.ndim == 2):
        got = f"{getattr(image, 'dtype', type(image).__name__)} {np.shape(image)}"
        fail(where, f"frame {n}: image is {got}; expected a 2-D uint8 (grey) array")
    size = f"{image.shape[1]}x{image.shape[0]}"
    if image.shape != (cam.height, cam.width):
        fail(where, f"frame {n}: image is {size} but its camera says {cam.width}x{cam.height}")
    if last is not None and image.shape != last.image.shape:
        fail(where, f"frame {n}: size {size} differs from the first frame's")
    if not math.isfinite(frame.t) or (last is not None and frame.t <= last.t):
        before = last.t if last is not None else None
        fail(where, f"frame {n}: time {frame.t} does not follow the last one's {before}")


_END = object()


def _check_frames(where: str, platform: Any, frames: int) -> None:
    """Up to ``frames`` frames, each followed by ``apply``, as the pipeline does."""
    iterator = iter(call(where, "frames()", platform.frames))
    last: Frame | None = None
    try:
        for n in range(frames):
            frame = call(where, f"frames() at frame {n}", next, iterator, _END)
            if frame is _END:
                break
            _check_frame(where, n, frame, last)
            call(where, "apply(Command(0.0, 0.0))", platform.apply, Command(0.0, 0.0))
            last = frame
    finally:
        close = getattr(iterator, "close", None)
        if callable(close):
            close()
    if last is None:
        fail(where, "frames() yielded no frame")


def check_platform(cls: type[Any], config: BaseModel | None = None, frames: int = 3) -> None:
    """A short run, driven the way the pipeline drives a platform, then a failing one.

    The run: ``with platform:`` (``__enter__`` must give an object with ``frames``
    and ``apply``), ``frames`` frames, each followed by ``apply(Command(0.0, 0.0))``
    (a stop: safe on any robot), then ``__exit__``; ``facts()`` and ``metrics()``
    must then be mappings with string keys. Every frame must be a :class:`Frame`
    whose image is a 2-D uint8 array of its camera's size, one size for all frames,
    at finite, strictly increasing times. The failing run, on a fresh instance,
    raises inside the ``with`` after one frame: ``__exit__`` still runs and must let
    that error through (not raise another, not return True).

    It opens the platform, built from ``config`` or, as in every check, from the
    Config defaults (and ``example_config``): give a config that opens cheaply (a
    tiny recording, a short episode). A platform that needs a robot or hardware to
    open can be checked with :func:`check_class` alone.
    """
    where = describe("platform", cls)
    platform = build("platform", cls, config)
    with platform as entered:
        if not all(callable(getattr(entered, m, None)) for m in ("frames", "apply")):
            fail(where, f"__enter__() returned {entered!r}; expected the platform")
        _check_frames(where, entered, frames)
    for method in ("facts", "metrics"):
        got = call(where, f"{method}()", getattr(platform, method))
        if not (isinstance(got, Mapping) and all(isinstance(k, str) for k in got)):
            fail(where, f"{method}() returned {got!r}; expected a mapping with str keys")
    second = build("platform", cls, config)
    try:
        with second as entered:
            _check_frames(where, entered, 1)
            raise _Probe
    except _Probe:
        pass
    except AssertionError:
        raise
    except Exception as exc:
        fail(where, f"__exit__ raised {type(exc).__name__} after a failed run: {exc}")
    else:
        fail(where, "__exit__ swallowed an error raised in the run; it must return None")
