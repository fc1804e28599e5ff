"""Conformance checks a plugin author runs on their own stage.

``check_stage("detector", MyDetector)`` (or ``check_detector`` etc.) builds the stage
the way a pipeline does, from its ``Config`` defaults plus the ``type:`` tag the
core adds, and exercises it on synthetic images with known answers: what the
tracker, the tau field and the supervisor silently rely on (a platform: a short run,
driven as the pipeline drives it). A failure is an
``AssertionError`` naming the stage and the broken promise, so it reads well in
pytest and in a plain script. tauframe's own test suite runs every registered
stage through these checks.

This path is the plugin author's API; inside, :mod:`.harness` builds a stage and
words a failure, :mod:`.checks` holds the checks of the per-frame stages and
:mod:`.platform` the platform's.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from pydantic import BaseModel

from .checks import SHIFT as SHIFT
from .checks import SHIFT_TOLERANCE_PX as SHIFT_TOLERANCE_PX
from .checks import TAU_TRUE_S as TAU_TRUE_S
from .checks import (
    check_controller,
    check_detector,
    check_flow,
    check_rois,
    check_tau,
)
from .checks import shifted_pair as shifted_pair
from .checks import zoom_flow as zoom_flow
from .checks import zoom_frame as zoom_frame
from .harness import HEIGHT as HEIGHT
from .harness import WIDTH as WIDTH
from .harness import build as build
from .harness import check_class as check_class
from .harness import default_config as default_config
from .harness import needs_config as needs_config
from .platform import check_platform

__all__ = [
    "check_controller",
    "check_detector",
    "check_flow",
    "check_platform",
    "check_rois",
    "check_stage",
    "check_tau",
]

_CHECKS: dict[str, Callable[[type[Any], BaseModel | None], None]] = {
    "detector": check_detector,
    "flow": check_flow,
    "tau": check_tau,
    "rois": check_rois,
    "controller": check_controller,
    "platform": check_platform,
}


def check_stage(kind: str, cls: type[Any], config: BaseModel | None = None) -> None:
    """Run the checks of ``kind`` on ``cls``; raises AssertionError on the first failure."""
    if kind not in _CHECKS:
        raise ValueError(f"unknown stage kind {kind!r} (kinds: {', '.join(_CHECKS)})")
    _CHECKS[kind](cls, config)
