"""tauframe: vision-based navigation with sparse optical flow and time-to-transit.

This module is the plugin author's API: everything a third-party stage needs is
importable from ``tauframe`` itself, so a plugin does not depend on where inside the
package a name happens to live. Names are resolved on first use (PEP 562), which
keeps ``import tauframe`` — and so ``tauframe --help`` — free of numpy, OpenCV and
pydantic.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

#: public name -> the module that defines it
_EXPORTS: dict[str, str] = {
    # registration
    "hookimpl": "tauframe.extend.hookspecs",
    "Register": "tauframe.extend.hookspecs",
    # stage protocols
    "Detector": "tauframe.core.stages",
    "FlowEstimator": "tauframe.core.stages",
    "TauEstimator": "tauframe.core.stages",
    "RoiLayout": "tauframe.core.stages",
    "Controller": "tauframe.core.stages",
    "Platform": "tauframe.core.stages",
    "OpenLoopPlatform": "tauframe.core.stages",
    # data flowing between stages
    "CameraModel": "tauframe.core.types",
    "Truth": "tauframe.core.types",
    "Frame": "tauframe.core.types",
    "Flow": "tauframe.core.types",
    "TauField": "tauframe.core.types",
    "Roi": "tauframe.core.types",
    "RoiReading": "tauframe.core.types",
    "Readings": "tauframe.core.types",
    "Command": "tauframe.core.types",
    "ControlState": "tauframe.core.types",
    "FloatArray": "tauframe.core.types",
    "BoolArray": "tauframe.core.types",
    "Image": "tauframe.core.types",
    # shared platform config pieces
    "Intrinsics": "tauframe.config.settings",
    # errors a plugin may raise
    "UserError": "tauframe.errors",
    "ConfigError": "tauframe.errors",
    "DataError": "tauframe.errors",
    "PluginError": "tauframe.errors",
}

__all__ = [
    "BoolArray",
    "CameraModel",
    "Command",
    "ConfigError",
    "ControlState",
    "Controller",
    "DataError",
    "Detector",
    "FloatArray",
    "Flow",
    "FlowEstimator",
    "Frame",
    "Image",
    "Intrinsics",
    "OpenLoopPlatform",
    "Platform",
    "PluginError",
    "Readings",
    "Register",
    "Roi",
    "RoiLayout",
    "RoiReading",
    "TauEstimator",
    "TauField",
    "Truth",
    "UserError",
    "__version__",
    "hookimpl",
    "testing",
]

if TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs only
    from tauframe import testing
    from tauframe.config.settings import Intrinsics
    from tauframe.core.stages import (
        Controller,
        Detector,
        FlowEstimator,
        OpenLoopPlatform,
        Platform,
        RoiLayout,
        TauEstimator,
    )
    from tauframe.core.types import (
        BoolArray,
        CameraModel,
        Command,
        ControlState,
        FloatArray,
        Flow,
        Frame,
        Image,
        Readings,
        Roi,
        RoiReading,
        TauField,
        Truth,
    )
    from tauframe.errors import ConfigError, DataError, PluginError, UserError
    from tauframe.extend.hookspecs import Register, hookimpl


def __getattr__(name: str) -> Any:
    if name == "testing":
        return importlib.import_module("tauframe.testing")
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'tauframe' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
