"""The YAML pipeline: loading, ``--set`` overrides, validation, one-line errors.

The pipeline model is built from the registry: each stage section is a union of the
registered stages' config models, discriminated by ``type:``, so a third-party
stage is configurable exactly like a built-in one and ``tauframe schema`` lists it.
``type:`` is required in every stage section that is present, whether one stage of
that kind is installed or several, so a config does not change meaning when a
plugin is installed. The model derives from
:class:`~tauframe.config.settings.PipelineConfig`, the static type that ``load`` and
``validate`` return. pydantic is used here, at the boundary, and nowhere in the
per-frame path.
"""

from __future__ import annotations

import copy
import functools
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Annotated, Any, Literal, Union, cast

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, create_model

from tauframe.config.errors import (
    TOP,
    Lines,
    capped,
    dotted,
    format_errors,
    line_of,
    non_finite,
    too_large,
    yaml_problem,
)
from tauframe.config.settings import PipelineConfig, RoiStageConfig, StageConfig
from tauframe.core.stages import STAGE_KINDS
from tauframe.errors import ConfigError
from tauframe.extend.registry import Registry, StageInfo

__all__ = ["Lines", "format_errors"]  # re-exported: callers format sub-config errors

#: config section -> stage kind, for the sections that hold one stage
SECTIONS = {k.section: k.kind for k in STAGE_KINDS if k.named is None}
#: the seed pipeline's stage for a single-stage section that is left out
DEFAULTS = {k.section: k.default for k in STAGE_KINDS if k.named is None and k.default}
MAX_CONFIG_BYTES = 1_000_000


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


# --- loading -------------------------------------------------------------------
#
# A config is data, never code, and a few hundred bytes of YAML must not be able to
# hang or crash the loader: safe loading only (and any tag other than YAML's own
# plain types is refused, naming its key), no more than MAX_DEPTH levels of nesting
# (the composer recurses), and no more than MAX_NODES values once aliases are
# counted as copies ("billion laughs": nine aliases of nine aliases of ... are
# refused when the count passes the limit, before anything is expanded).

MAX_DEPTH = 64
MAX_NODES = 200_000
_PLAIN = "tag:yaml.org,2002:"
_ALLOWED_TAGS = {_PLAIN + t for t in ("str", "int", "float", "bool", "null", "map", "seq")}


def _scan(text: str, source: str) -> None:
    """Check depth, document count and the expanded size from the parser's events."""
    depth = 0
    count = 0  # values, with every alias counted as a copy of its anchor
    sizes: dict[str, int] = {}
    open_: list[tuple[str | None, int]] = []  # (anchor, count at start) per collection
    documents = 0
    for event in yaml.parse(text, Loader=yaml.SafeLoader):
        anchor = getattr(event, "anchor", None)
        if isinstance(event, yaml.DocumentStartEvent):
            documents += 1
            if documents > 1:
                raise _located(source, text, event, "only one YAML document per config")
        elif isinstance(event, yaml.AliasEvent):
            if event.anchor not in sizes:
                raise _located(source, text, event, f"alias *{event.anchor} has no anchor")
            count += sizes[event.anchor]
        elif isinstance(event, yaml.ScalarEvent):
            count += 1
            if anchor is not None:
                sizes[anchor] = 1
        elif isinstance(event, yaml.MappingStartEvent | yaml.SequenceStartEvent):
            depth += 1
            count += 1
            open_.append((anchor, count))
            if depth > MAX_DEPTH:
                raise _located(source, text, event, f"nested deeper than {MAX_DEPTH} levels")
        elif isinstance(event, yaml.MappingEndEvent | yaml.SequenceEndEvent):
            depth -= 1
            name, start = open_.pop()
            if name is not None:
                sizes[name] = count - start + 1
        if count > MAX_NODES:
            raise _located(
                source,
                text,
                event,
                f"more than {MAX_NODES} values (aliases counted as copies); refused",
            )


def _located(source: str, text: str, event: Any, what: str) -> ConfigError:
    """A problem found at a parser event, as one line with its line and key path."""
    exc = yaml.MarkedYAMLError(problem=what, problem_mark=event.start_mark)
    line = yaml_problem(source, text[: event.start_mark.index], exc)
    return ConfigError([line.replace("YAML syntax error", "YAML error", 1)])


def _check_nodes(
    node: Any, prefix: tuple[str, ...], source: str, out: dict[tuple[str, ...], int]
) -> None:
    """Tags, keys and the line of every key; a problem is one ConfigError line."""
    where = f"{source}:{node.start_mark.line + 1}: {dotted(prefix)}"
    if node.tag not in _ALLOWED_TAGS:
        tag = str(node.tag).replace(_PLAIN, "!!")
        raise ConfigError(
            [
                f"{where}: YAML error: tag {tag!r} is not allowed: a config holds plain data"
                " (mappings, lists, strings, numbers, booleans, null)"
            ]
        )
    if isinstance(node, yaml.MappingNode):
        seen: dict[str, int] = {}
        for key, value in node.value:
            if not isinstance(key, yaml.ScalarNode) or key.tag == _PLAIN + "null":
                what = "an empty (null) key" if isinstance(key, yaml.ScalarNode) else "a key"
                at = f"{source}:{key.start_mark.line + 1}: {dotted(prefix)}"
                raise ConfigError([f"{at}: YAML error: {what} that is not a name"])
            name = str(key.value)
            if not name.isprintable():
                at = f"{source}:{key.start_mark.line + 1}: {dotted(prefix)}"
                raise ConfigError([f"{at}: YAML error: key {name!r} has control characters"])
            if name in seen and name != "<<":
                raise ConfigError(
                    [
                        f"{source}:{key.start_mark.line + 1}: {dotted((*prefix, name))}:"
                        f" YAML error: duplicate key (first on line {seen[name]})"
                    ]
                )
            seen[name] = key.start_mark.line + 1
            path = (*prefix, name)
            out.setdefault(path, key.start_mark.line + 1)
            _check_nodes(value, path, source, out)
    elif isinstance(node, yaml.SequenceNode):
        for i, value in enumerate(node.value):
            path = (*prefix, str(i))
            out.setdefault(path, value.start_mark.line + 1)
            _check_nodes(value, path, source, out)


def safe_load(text: str, source: str) -> tuple[Any, dict[tuple[str, ...], int]]:
    """YAML text to data and the line of every key; every failure is one ConfigError."""
    try:
        _scan(text, source)
        loader = yaml.SafeLoader(text)
        try:
            node = loader.get_single_node()
            lines: dict[tuple[str, ...], int] = {}
            if node is not None:
                _check_nodes(node, (), source, lines)
            data = loader.construct_document(node) if node is not None else None
        finally:
            loader.dispose()
    except yaml.YAMLError as exc:
        raise ConfigError([yaml_problem(source, text, exc)]) from None
    except RecursionError:  # not reachable within MAX_DEPTH; a last line of defence
        raise ConfigError([f"{source}: {TOP}: nested too deeply"]) from None
    return data, lines


def _parse(path: Path) -> tuple[dict[str, Any], dict[tuple[str, ...], int]]:
    """Safe-load a YAML mapping and the line of every key; each failure is a
    one-line ConfigError naming the file."""
    if path.is_dir():
        raise ConfigError([f"{path}: is a folder; expected a config file (YAML)"])
    if not path.is_file():
        what = "not a regular file" if path.exists() else "no such config file"
        raise ConfigError([f"{path}: {what}"])
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ConfigError([f"{path}: cannot read this file ({exc.strerror or exc})"]) from None
    if len(raw) > MAX_CONFIG_BYTES:
        raise ConfigError(
            [f"{path}: {TOP}: config is {len(raw)} bytes; at most {MAX_CONFIG_BYTES}"]
        )
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError([f"{path}: {TOP}: not UTF-8 text ({exc.reason})"]) from None
    data, lines = safe_load(text, str(path))
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(
            [f"{path}: {TOP}: expected a mapping of sections, got {type(data).__name__}"]
        )
    return data, lines


def read_yaml(path: Path) -> dict[str, Any]:
    """Safe-load a YAML mapping; every failure is a one-line ConfigError naming the file."""
    return _parse(Path(path))[0]


def section_defaults(registry: Registry) -> dict[str, Any]:
    """What each left-out stage section means, as the least data that says it: only the
    default stage's ``type:``, so a ``--set`` that switches the type keeps no keys of
    the old stage."""
    out: dict[str, Any] = {}
    for row in STAGE_KINDS:
        if row.default is None or row.default not in registry.names(row.kind):
            continue
        entry = {"type": row.default}
        out[row.section] = entry if row.named is None else {row.named: entry}
    return out


def apply_overrides(
    data: dict[str, Any],
    overrides: Iterable[str],
    source: str,
    defaults: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Apply ``a.b.c=value`` overrides (value parsed as YAML) to a copy of ``data``.

    A section the file leaves out starts from ``defaults`` (see
    :func:`section_defaults`), so ``--set flow.win_size=15`` tunes the default flow
    stage; other missing keys on the way are created. Keys that a switched
    ``type`` does not know are left to validation, which names them."""
    out = copy.deepcopy(data)
    for item in overrides:
        key, sep, raw = item.partition("=")
        key = key.strip()
        if not sep or not key or "" in key.split(".") or not key.isprintable():
            raise ConfigError(
                [f"{source}: --set {item!r}: expected KEY=VALUE, e.g. detector.type=fast"]
            )
        where = f"{source}: --set {key}"
        try:
            value, _ = safe_load(raw, where)
        except ConfigError as exc:
            why = exc.problems[0][len(where) :].split(": ", 2)[-1]
            raise ConfigError([f"{where}: value {raw!r} is not valid YAML: {why}"]) from None
        parts = key.split(".")
        if defaults is not None and parts[0] not in out and parts[0] in defaults:
            out[parts[0]] = copy.deepcopy(defaults[parts[0]])
        node: Any = out
        for i, part in enumerate(parts[:-1]):
            nxt = _child(node, part)
            if nxt is None:
                nxt = {}
                _assign(node, part, nxt, key, source)
            elif not isinstance(nxt, dict | list):
                where = ".".join(parts[: i + 1])
                raise ConfigError([f"{source}: --set {key}: {where} is a value, not a section"])
            node = nxt
        _assign(node, parts[-1], value, key, source)
    return out


def _child(node: Any, part: str) -> Any:
    if isinstance(node, dict):
        return node.get(part)
    if isinstance(node, list) and part.isdigit() and int(part) < len(node):
        return node[int(part)]
    return None


def _assign(node: Any, part: str, value: Any, key: str, source: str) -> None:
    if isinstance(node, dict):
        node[part] = value
    elif isinstance(node, list) and part.isdigit() and int(part) < len(node):
        node[int(part)] = value
    else:
        raise ConfigError([f"{source}: --set {key}: no list item {part!r} to set"])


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
    raw, lines = _parse(path)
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
