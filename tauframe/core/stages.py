"""The stage kinds: the protocol of each, the one table of kinds, the class contract.

A stage is any class with a ``name`` (what a config's ``type:`` selects), a pydantic
``Config`` model of its parameters, and the method(s) of its kind; it is built as
``cls(config)``. Plugins need not import or subclass anything from here: these
protocols are checked structurally (mypy, and :mod:`tauframe.testing` at run time).
:data:`STAGE_KINDS` is the single list of kinds; hooks, config sections, defaults
and eval-tau's perception stages are derived from it. :class:`OpenLoopPlatform` is
an optional base for platforms that only play frames.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from types import TracebackType
from typing import Any, ClassVar, Protocol, Self, runtime_checkable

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

    A platform whose config names something no field validator can see (the
    ``pybullet`` platform's world file, a robot that must fit in it) may also
    define a classmethod ``check(config)``: ``tauframe validate``
    (``Pipeline.check_only``) calls it with the validated section, and it raises a
    UserError (one line) or returns None, without opening the platform (no
    simulator, robot or recording). It is optional, so it is not part of the
    protocol's required members.
    """

    name: ClassVar[str]
    Config: ClassVar[type[BaseModel]]

    def __enter__(self) -> Platform: ...

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
        /,
    ) -> None: ...

    def frames(self) -> Iterator[Frame]: ...

    def apply(self, command: Command) -> None: ...

    def facts(self) -> Mapping[str, Any]: ...

    def metrics(self) -> Mapping[str, Any]: ...


# --- the stage kinds -------------------------------------------------------------


@dataclass(frozen=True)
class StageKind:
    """One kind of stage, and everything tauframe derives from it: the registry's
    kinds, the hook that registers it, the pipeline config's section and its
    default, and whether eval-tau and the benchmark run it (the perception half).

    ``named`` marks a section that maps names to stages (``controllers``): a
    left-out section is then ``{named: {type: default}}``; otherwise the section
    holds one stage and a left-out one is ``{type: default}`` (``default`` None:
    the section is required).
    """

    kind: str
    protocol: type
    hook: str
    section: str
    default: str | None = None
    named: str | None = None
    perception: bool = False

    @property
    def methods(self) -> tuple[str, ...]:
        """The methods a stage class must have: the protocol's public ones, and the
        context-manager pair where the protocol has it (a platform)."""
        own = self.protocol.__dict__
        return tuple(
            m
            for m in own
            if callable(own[m]) and (not m.startswith("_") or m in ("__enter__", "__exit__"))
        )


#: every stage kind, in the order of the pipeline config's sections (a saved
#: config lists them in this order)
STAGE_KINDS: tuple[StageKind, ...] = (
    StageKind("platform", Platform, "register_platforms", "platform"),
    StageKind("detector", Detector, "register_detectors", "detector", "orb", perception=True),
    StageKind("flow", FlowEstimator, "register_flow", "flow", "pyrlk", perception=True),
    StageKind("tau", TauEstimator, "register_tau", "tau", "magnitude", perception=True),
    StageKind("rois", RoiLayout, "register_rois", "rois", "paper5", perception=True),
    StageKind(
        "controller", Controller, "register_controllers", "controllers", "tau_balancing", "balance"
    ),
)
#: stage kind -> its row
KINDS: dict[str, StageKind] = {k.kind: k for k in STAGE_KINDS}


def class_problem(kind: str, cls: object) -> str | None:
    """What is wrong with ``cls`` as a stage class of ``kind``, or None.

    The one statement of the class-level contract: the registry turns a problem into
    a PluginError at registration, :func:`tauframe.testing.check_class` into an
    AssertionError. ``Config`` must be frozen (a running pipeline cannot change its
    own parameters) and forbid extra keys (a misspelt key is an error, whichever
    loader reads it); ``type`` is the core's, added to every section.
    """
    if not isinstance(cls, type):
        return "register() takes the stage class, not an instance"
    name = getattr(cls, "name", None)
    if not isinstance(name, str) or not name.isidentifier():
        return f"class attribute 'name' must be an identifier string, got {name!r}"
    model = getattr(cls, "Config", None)
    if not (isinstance(model, type) and issubclass(model, BaseModel)):
        return f"class attribute 'Config' must be a pydantic model class, got {model!r}"
    if "type" in model.model_fields:
        return "its Config must not define 'type' (tauframe adds it)"
    if model.model_config.get("extra") != "forbid":
        return 'its Config needs model_config extra="forbid" so a misspelt key is an error'
    if not model.model_config.get("frozen"):
        return "its Config needs model_config frozen=True so a run cannot change it"
    missing = [m for m in KINDS[kind].methods if not callable(getattr(cls, m, None))]
    if missing:
        return f"missing method(s) {', '.join(missing)} of a {kind}"
    return None


# --- an optional base ------------------------------------------------------------


class OpenLoopPlatform:
    """Optional base for a platform whose frames do not depend on the commands: a
    recording, a scripted scene. Nothing needs opening or stopping, so entering and
    leaving do nothing, ``apply`` drops the command (override it to log them), and
    ``facts`` says ``open_loop``. A subclass gives ``name``, ``Config``,
    ``__init__`` and ``frames()``; the registry checks that ``frames`` is there.
    """

    name: ClassVar[str]
    Config: ClassVar[type[BaseModel]]

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc_info: object) -> None:
        """Nothing to close; an error in the run goes on (returns None, not True)."""

    def apply(self, command: Command) -> None:
        """Open loop: the recording cannot act on a command."""

    def facts(self) -> Mapping[str, Any]:
        """Extend with ``{**super().facts(), ...}``."""
        return {"type": self.name, "open_loop": True}

    def metrics(self) -> Mapping[str, Any]:
        return {}
