"""The protocol of each stage kind.

A stage is any class with a ``name`` (what a config's ``type:`` selects), a pydantic
``Config`` model of its parameters, and the method(s) of its kind; it is built as
``cls(config)``. Plugins need not import or subclass anything from here: these
protocols are checked structurally (mypy, and :mod:`tauframe.testing` at run time).
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from types import TracebackType
from typing import Any, ClassVar, Protocol, runtime_checkable

from pydantic import BaseModel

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
    TauField,
)


class Stage(Protocol):
    name: ClassVar[str]
    Config: ClassVar[type[BaseModel]]


@runtime_checkable
class Detector(Protocol):
    """Finds new features; ``mask`` (uint8, nonzero = allowed) keeps them off live tracks."""

    name: ClassVar[str]
    Config: ClassVar[type[BaseModel]]

    def detect(self, image: Image, mask: Image | None, max_points: int) -> FloatArray: ...


@runtime_checkable
class FlowEstimator(Protocol):
    """Moves points from ``prev`` to ``image``; returns new positions and a validity mask."""

    name: ClassVar[str]
    Config: ClassVar[type[BaseModel]]

    def track(
        self, prev: Image, image: Image, points: FloatArray
    ) -> tuple[FloatArray, BoolArray]: ...


@runtime_checkable
class TauEstimator(Protocol):
    """Turns flow into per-feature tau; ``omega`` (rad/s, camera frame) enables derotation.

    A stage that needs more than the flow (the ``eulerian`` oracle reads the
    simulator's depth) may also define ``observe(frame)``: the pipeline then calls it
    with the frame just before ``estimate``. It is optional, so it is not part of
    the protocol's required members.
    """

    name: ClassVar[str]
    Config: ClassVar[type[BaseModel]]

    def estimate(self, flow: Flow, camera: CameraModel, omega: FloatArray | None) -> TauField: ...


@runtime_checkable
class RoiLayout(Protocol):
    """Names and rectangles of the regions of interest for an image size."""

    name: ClassVar[str]
    Config: ClassVar[type[BaseModel]]

    def regions(self, width: int, height: int) -> list[Roi]: ...


@runtime_checkable
class Controller(Protocol):
    """A steering law. ``rois`` names the ROI readings it needs (checked against the layout)."""

    name: ClassVar[str]
    Config: ClassVar[type[BaseModel]]

    def rois(self) -> set[str]: ...

    def command(self, readings: Readings, state: ControlState) -> Command: ...


@runtime_checkable
class Platform(Protocol):
    """Where frames come from and commands go: a simulator, a robot or a recording.

    Used as a context manager so a real robot is always stopped on the way out.
    ``facts`` describes the platform for summary.json; ``metrics`` adds what it
    measured during the run (episode outcome, collisions, ...).
    """

    name: ClassVar[str]
    Config: ClassVar[type[BaseModel]]

    def __enter__(self) -> Platform: ...

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None: ...

    def frames(self) -> Iterator[Frame]: ...

    def apply(self, command: Command) -> None: ...

    def facts(self) -> Mapping[str, Any]: ...

    def metrics(self) -> Mapping[str, Any]: ...


#: stage kind -> (protocol, config section name, hook name)
KINDS: dict[str, type] = {
    "detector": Detector,
    "flow": FlowEstimator,
    "tau": TauEstimator,
    "rois": RoiLayout,
    "controller": Controller,
    "platform": Platform,
}
