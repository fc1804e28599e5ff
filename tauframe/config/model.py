"""The pipeline's config model, built from the registry, and loading a config with it.

The pipeline model is built from the registry: each stage section is a union of the
registered stages' config models, discriminated by ``type:``, so a third-party
stage is configurable exactly like a built-in one and ``tauframe schema`` lists it.
``type:`` is required in every stage section that is present, whether one stage of
that kind is installed or several, so a config does not change meaning when a
plugin is installed. The model derives from
:class:`~tauframe.config.settings.PipelineConfig`, the static type that ``load`` and
``validate`` return. pydantic is used here, at the boundary, and nowhere in the
per-frame path.

:func:`load` is the whole way from a file to a validated config: safe YAML with the
line of every key (:mod:`tauframe.config.loader`), ``--set`` overrides
(:mod:`tauframe.config.overrides`), validation, one line per problem
(:mod:`tauframe.config.errors`).
"""

from __future__ import annotations

import functools
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Annotated, Any, Literal, Union, cast

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, create_model

from tauframe.config.errors import (
    Lines,
    capped,
    dotted,
    format_errors,
    line_of,
    non_finite,
    too_large,
)
from tauframe.config.loader import read_mapping
from tauframe.config.overrides import apply_overrides, section_defaults
from tauframe.config.settings import PipelineConfig, RoiStageConfig, StageConfig
from tauframe.core.stages import STAGE_KINDS
from tauframe.errors import ConfigError
from tauframe.extend.registry import Registry, StageInfo

__all__ = ["Lines", "format_errors"]  # re-exported: callers format sub-config errors

#: config section -> stage kind, for the sections that hold one stage
SECTIONS = {k.section: k.kind for k in STAGE_KINDS if k.named is None}
#: the seed pipeline's stage for a single-stage section that is left out
DEFAULTS = {k.section: k.default for k in STAGE_KINDS if k.named is None and k.default}


@functools.lru_cache(maxsize=256)
def tagged_config(info: StageInfo) -> type[StageConfig]:
    """The stage's own Config plus a required ``type: Literal[name]``, forbidding
    unknown keys. Cached: a section's default and the union member validated from
    YAML must be the same class, or a saved config would not compare equal."""
    tagged = RoiStageConfig if info.kind == "rois" else StageConfig
    bases: tuple[type[BaseModel], ...] = (info.cls.Config, tagged)
    tag: Any = Literal[info.name]
    model = cast(
        type[StageConfig],
        create_model(f"{info.kind}_{info.name}", __base__=bases, type=(tag, ...)),
    )
    settings: Any = {**model.model_config, "extra": "forbid", "frozen": True}
    model.model_config = ConfigDict(**settings)  # type: ignore[typeddict-item]
    model.model_rebuild(force=True)
    return model


def _union(registry: Registry, kind: str) -> Any:
    models = [tagged_config(registry.get(kind, n)) for n in registry.names(kind)]
    if not models:
        return None
    if len(models) == 1:
        return models[0]
    return Annotated[Union[tuple(models)], Field(discriminator="type")]  # noqa: UP007


def _default(registry: Registry, kind: str, name: str) -> Any:
    return functools.partial(tagged_config(registry.get(kind, name)), type=name)


def _entry(named: str, make: Any) -> dict[str, Any]:
    """A named section's default: one entry, the default stage under its name."""
    return {named: make()}


@functools.lru_cache(maxsize=8)
def _pipeline_model(registry: Registry) -> type[PipelineConfig]:
    """PipelineConfig plus one field per stage section, in the table's order."""
    fields: dict[str, Any] = {}
    for row in STAGE_KINDS:
        union = _union(registry, row.kind)
        if union is None:
            continue
        default = row.default if row.default in registry.names(row.kind) else None
        make = _default(registry, row.kind, default) if default is not None else None
        if row.named is None:
            fields[row.section] = (union, ... if make is None else Field(default_factory=make))
        else:
            factory: Any = dict if make is None else functools.partial(_entry, row.named, make)
            mapping: Any = dict[str, union]  # type: ignore[valid-type]
            fields[row.section] = (mapping, Field(default_factory=factory))
    return create_model("Pipeline", __base__=PipelineConfig, **fields)


def pipeline_model(registry: Registry) -> type[PipelineConfig]:
    return _pipeline_model(registry)


def json_schema(registry: Registry) -> dict[str, Any]:
    return pipeline_model(registry).model_json_schema()


def validate(
    data: Mapping[str, Any], registry: Registry, source: str, lines: Lines | None = None
) -> PipelineConfig:
    """Validate raw config data against the registry's pipeline model."""
    missing = [f"{k.section} ({k.kind})" for k in STAGE_KINDS if not registry.names(k.kind)]
    if missing:
        raise ConfigError(
            [f"{source}: no stage registered for {', '.join(missing)}; is a plugin disabled?"]
        )
    model = pipeline_model(registry)
    try:
        config = model.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_errors(source, data, exc, model, lines)) from None
    dumped = config.model_dump()
    bad = non_finite(source, dumped, lines) + too_large(source, dumped, lines)
    bad += bools_as_numbers(source, data, dumped, lines)
    if bad:
        raise ConfigError(bad)
    return config


def bools_as_numbers(source: str, raw: Any, dumped: Any, lines: Lines | None) -> list[str]:
    """A line for every boolean the config gave where a number was validated: pydantic
    takes ``true`` as 1 for a number, and YAML reads ``yes``, ``on`` and ``true`` as
    booleans, so ``platform.fps: yes`` would run at 1 frame/s."""
    problems: list[str] = []

    def walk(given: Any, value: Any, path: tuple[str, ...]) -> None:
        if isinstance(given, bool):
            if isinstance(value, int | float) and not isinstance(value, bool):
                problems.append(
                    f"{source}{line_of(lines, path)}: {dotted(path)}: expected a number, got"
                    f" {str(given).lower()} (YAML reads yes/no/on/off/true/false as booleans)"
                )
        elif isinstance(given, Mapping) and isinstance(value, Mapping):
            for key, item in given.items():
                if isinstance(key, str) and key in value:
                    walk(item, value[key], (*path, key))
        elif isinstance(given, list) and isinstance(value, list | tuple):
            for i, (item, got) in enumerate(zip(given, value, strict=False)):
                walk(item, got, (*path, str(i)))

    walk(raw, dumped, ())
    return capped(problems)


def load(path: Path | str, registry: Registry, overrides: Iterable[str] = ()) -> PipelineConfig:
    path = Path(path)
    overrides = list(overrides)
    raw, lines = read_mapping(path)
    defaults = section_defaults(registry) if overrides else None
    data = apply_overrides(raw, overrides, str(path), defaults)
    marked: dict[tuple[str, ...], int | None] = dict(lines)
    for item in overrides:
        changed = tuple(item.partition("=")[0].strip().split("."))
        marked = {p: n for p, n in marked.items() if p[: len(changed)] != changed}
        marked[changed] = None
    return validate(data, registry, str(path), marked)


def dump(config: BaseModel) -> str:
    """The resolved config as YAML, every default filled in, loadable again."""
    return yaml.safe_dump(config.model_dump(mode="json"), sort_keys=False)
