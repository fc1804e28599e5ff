"""``--set`` overrides: ``a.b.c=value`` applied to a config's data before validation.

A value is parsed as YAML (safely, :func:`tauframe.config.loader.safe_load`), so
``--set platform.fps=15`` is a number and ``--set rois.type=bands`` a string; a
section the file leaves out starts from what leaving it out means
(:func:`section_defaults`), so an override tunes the default stage rather than
creating a section with no ``type:``.
"""

from __future__ import annotations

import copy
from collections.abc import Iterable, Mapping
from typing import Any

from tauframe.config.loader import safe_load
from tauframe.core.stages import STAGE_KINDS
from tauframe.errors import ConfigError
from tauframe.extend.registry import Registry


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
