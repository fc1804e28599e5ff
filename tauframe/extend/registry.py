"""The registry of stage classes, filled by the plugins' register hooks.

It owns the rules every later piece relies on: a stage class meets the class
contract when it is registered (:func:`tauframe.core.stages.class_problem`: a
``name``, a frozen ``Config`` forbidding extra keys, the methods of its kind), a
(kind, name) pair has exactly one provider (a second is an error naming both
distributions), and an unknown name gets a "did you mean" suggestion.
:meth:`Registry.build` makes the stage a validated config section names.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import pluggy

from tauframe.config.settings import StageConfig
from tauframe.core.stages import class_problem
from tauframe.errors import PluginError
from tauframe.extend.hookspecs import HOOK_KINDS

NOT_INSTALLED = "(not installed)"


@dataclass(frozen=True)
class StageInfo:
    kind: str
    name: str
    cls: type[Any]
    plugin: str
    distribution: str
    version: str

    @property
    def provider(self) -> str:
        if self.distribution == NOT_INSTALLED:
            return f"plugin {self.plugin!r} (not from an installed distribution)"
        return f"{self.distribution} {self.version} (plugin {self.plugin!r})"


def suggest(name: str, choices: Iterator[str] | list[str]) -> str:
    """ "; did you mean 'orb'?" or "" — the hint appended to unknown-name errors."""
    close = difflib.get_close_matches(name, list(choices), n=1, cutoff=0.6)
    return f"; did you mean {close[0]!r}?" if close else ""


class Registry:
    def __init__(self) -> None:
        self._stages: dict[tuple[str, str], StageInfo] = {}

    def add(self, kind: str, cls: type[Any], plugin: str, distribution: str, version: str) -> None:
        _check_stage_class(kind, cls, plugin)
        info = StageInfo(kind, cls.name, cls, plugin, distribution, version)
        key = (kind, cls.name)
        if key in self._stages:
            old = self._stages[key]
            raise PluginError(
                f"{kind} {cls.name!r} is provided twice: by {old.provider} and by {info.provider}"
            )
        self._stages[key] = info

    def names(self, kind: str) -> list[str]:
        return sorted(n for k, n in self._stages if k == kind)

    def get(self, kind: str, name: str) -> StageInfo:
        try:
            return self._stages[(kind, name)]
        except KeyError:
            names = self.names(kind)
            raise KeyError(
                f"unknown {kind} {name!r}{suggest(name, names)} (registered: {', '.join(names)})"
            ) from None

    def build(self, kind: str, config: StageConfig) -> Any:
        """The stage that a validated section configures: the class its ``type:``
        names, called with the section (a KeyError for an unregistered name)."""
        return self.get(kind, config.type).cls(config)

    def __iter__(self) -> Iterator[StageInfo]:
        return iter(sorted(self._stages.values(), key=lambda s: (s.kind, s.name)))

    def __len__(self) -> int:
        return len(self._stages)


def _check_stage_class(kind: str, cls: type[Any], plugin: str) -> None:
    problem = class_problem(kind, cls)
    if problem is not None:
        where = f"plugin {plugin!r} registered {kind} {getattr(cls, '__name__', cls)!r}"
        raise PluginError(f"{where}: {problem}")


def build_registry(pm: pluggy.PluginManager) -> Registry:
    """Call every plugin's register hooks, attributing stages to their distribution."""
    dists = {id(plugin): dist for plugin, dist in pm.list_plugin_distinfo()}
    registry = Registry()
    for hook_name, kind in HOOK_KINDS.items():
        hook = getattr(pm.hook, hook_name)
        for impl in hook.get_hookimpls():
            dist = dists.get(id(impl.plugin))
            dist_name = dist.metadata["Name"] if dist is not None else NOT_INSTALLED
            version = dist.version if dist is not None else "-"

            def register(
                cls: type[Any],
                _kind: str = kind,
                _plugin: str = impl.plugin_name,
                _dist: str = dist_name,
                _version: str = version,
            ) -> None:
                registry.add(_kind, cls, _plugin, _dist, _version)

            try:
                impl.function(register=register)
            except PluginError:
                raise
            except Exception as exc:
                raise PluginError(
                    f"plugin {impl.plugin_name!r}: {hook_name} raised {type(exc).__name__}: {exc}"
                ) from exc
    return registry
