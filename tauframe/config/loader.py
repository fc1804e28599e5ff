"""Safe YAML loading: a config file to data and the line of every key.

A config is data, never code, and a few hundred bytes of YAML must not be able to
hang or crash the loader: safe loading only (and any tag other than YAML's own
plain types is refused, naming its key), no more than MAX_DEPTH levels of nesting
(the composer recurses), and no more than MAX_NODES values once aliases are
counted as copies ("billion laughs": nine aliases of nine aliases of ... are
refused when the count passes the limit, before anything is expanded). A file
that is not there, not UTF-8, larger than MAX_CONFIG_BYTES or not a mapping is
one ConfigError line naming it. The lines are what lets every later problem
(a bad ``--set``, a validation error) name the line it is on.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from tauframe.config.errors import TOP, dotted, yaml_problem
from tauframe.errors import ConfigError

MAX_CONFIG_BYTES = 1_000_000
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


def read_mapping(path: Path) -> tuple[dict[str, Any], dict[tuple[str, ...], int]]:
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
    return read_mapping(Path(path))[0]
