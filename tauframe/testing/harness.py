"""Building a stage the way a pipeline does, and reporting a broken promise.

Every conformance check (:mod:`.checks`, :mod:`.platform`) starts here: the class
contract the registry applies (:func:`check_class`), the config a pipeline passes
for ``{type: <name>}`` (:func:`default_config`), ``cls(config)`` (:func:`build`),
and the one way a check fails: an ``AssertionError`` naming the stage and what it
broke (:func:`fail`, :func:`call`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NoReturn

from pydantic import BaseModel, ValidationError

from tauframe.config.model import tagged_config
from tauframe.core.stages import KINDS, class_problem
from tauframe.core.synthetic import make_texture
from tauframe.extend.registry import StageInfo

#: the size of the synthetic test images: small enough to keep the checks fast
WIDTH, HEIGHT = 320, 240


def fail(where: str, message: str) -> NoReturn:
    raise AssertionError(f"{where}: {message}")


def call(where: str, label: str, fn: Callable[..., Any], *args: Any) -> Any:
    """Call a stage method; an exception becomes an AssertionError naming the call."""
    try:
        return fn(*args)
    except Exception as exc:
        fail(where, f"{label} raised {type(exc).__name__}: {exc}")


def describe(kind: str, cls: type[Any]) -> str:
    """How a failure names the stage: its kind, class and registered name."""
    return f"{kind} {getattr(cls, '__name__', cls)!r} (name {getattr(cls, 'name', '?')!r})"


def texture(seed: int = 7) -> Any:
    """A richly textured WIDTH x HEIGHT grey image (the same for the same seed)."""
    return make_texture(WIDTH, HEIGHT, seed)


def check_class(kind: str, cls: type[Any]) -> None:
    """The class-level contract the registry and config loader rely on (the same
    rule the registry applies at registration: :func:`tauframe.core.stages.class_problem`)."""
    if kind not in KINDS:
        raise ValueError(f"unknown stage kind {kind!r} (kinds: {', '.join(KINDS)})")
    problem = class_problem(kind, cls)
    if problem is not None:
        fail(describe(kind, cls), problem)


def default_config(kind: str, cls: type[Any]) -> BaseModel:
    """What a pipeline passes for ``{type: <name>}``: the Config defaults plus the
    ``type:`` tag. A stage whose Config has required fields (say, explicit ROI
    rectangles) may give the smallest valid one as a class attribute
    ``example_config`` (a mapping); the checks then use that."""
    where = describe(kind, cls)
    info = StageInfo(kind, cls.name, cls, "conformance", "-", "-")
    example = dict(getattr(cls, "example_config", None) or {})
    try:
        cls.Config.model_validate(example)
        return tagged_config(info).model_validate({**example, "type": cls.name})
    except ValidationError as exc:
        first = exc.errors()[0]
        loc = ".".join(str(p) for p in first["loc"])
        hint = "fix example_config" if example else "pass config= or set example_config"
        fail(where, f"Config() fails without arguments ({loc}: {first['msg']}); {hint}")


def needs_config(cls: type[Any]) -> list[str]:
    """Required Config fields not covered by an ``example_config``: such a stage cannot
    be checked without a config from its author."""
    example = getattr(cls, "example_config", None) or {}
    return [n for n, f in cls.Config.model_fields.items() if f.is_required() and n not in example]


def build(kind: str, cls: type[Any], config: BaseModel | None = None) -> Any:
    """Class checks, then ``cls(config)`` (default: :func:`default_config`)."""
    check_class(kind, cls)
    if config is None:
        config = default_config(kind, cls)
    try:
        return cls(config)
    except Exception as exc:
        fail(describe(kind, cls), f"cls(config) raised {type(exc).__name__}: {exc}")
