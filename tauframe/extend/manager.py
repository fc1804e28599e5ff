"""Building the pluggy plugin manager.

A fresh manager per call (nothing happens at import time), entry points from the
``tauframe`` group — tauframe's own stages come through that group too — minus the
names listed in ``TAUFRAME_DISABLE_PLUGINS``, then ``check_pending`` so a plugin
whose hook name is misspelt fails loudly instead of silently registering nothing.
Every way a plugin can break while loading becomes one :class:`PluginError` line
that names the plugin, so ``tauframe`` reports it instead of a pluggy traceback.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from importlib import metadata

import pluggy

from tauframe.errors import PluginError
from tauframe.extend import hookspecs
from tauframe.extend.registry import Registry, build_registry, suggest

GROUP = "tauframe"
DISABLE_ENV = "TAUFRAME_DISABLE_PLUGINS"


def disabled_plugins() -> set[str]:
    """Plugin (entry-point) names the user asked to skip, comma or space separated:
    the names in the ``plugin`` column of ``tauframe plugins``."""
    raw = os.environ.get(DISABLE_ENV, "")
    return {n for n in raw.replace(",", " ").split() if n}


def build_plugin_manager(
    *, autoload: bool = True, plugins: Iterable[tuple[str, object]] = ()
) -> pluggy.PluginManager:
    """A manager with the hookspecs, installed entry points (if ``autoload``) and
    explicitly given ``(name, module_or_object)`` plugins, which tests use to
    register throwaway plugins without installing anything."""
    pm = pluggy.PluginManager(GROUP)
    pm.add_hookspecs(hookspecs)
    for name in disabled_plugins():
        pm.set_blocked(name)
    for name, plugin in plugins:
        if pm.is_blocked(name):
            continue
        try:
            pm.register(plugin, name=name)
        except (pluggy.PluginValidationError, ValueError) as exc:
            raise PluginError(f"plugin {name!r}: {_one_line(exc)}") from None
    if autoload:
        _load_entry_points(pm)
    _check_pending(pm)
    return pm


def load_registry() -> Registry:
    """The registry of every installed stage: what ``tauframe run``, the sweep workers
    and the benchmarks build pipelines from. Tests replace this function (it is looked
    up at call time) to run a command against a registry of throwaway plugins."""
    return build_registry(build_plugin_manager())


def _load_entry_points(pm: pluggy.PluginManager) -> None:
    try:
        pm.load_setuptools_entrypoints(GROUP)
    except Exception as exc:
        # pluggy loads in distribution order and stops at the first failure, so the
        # culprit is the first entry point of the group that is not registered yet
        pending = [
            ep
            for ep in metadata.entry_points(group=GROUP)
            if not pm.has_plugin(ep.name) and not pm.is_blocked(ep.name)
        ]
        where = "an entry point"
        if pending:
            ep = pending[0]
            dist = f" of {ep.dist.name} {ep.dist.version}" if ep.dist is not None else ""
            where = f"entry point {ep.name!r} ({ep.value}){dist}"
        raise PluginError(
            f"{where} in group {GROUP!r} failed to load: {type(exc).__name__}: {_one_line(exc)}"
            f" (skip it with {DISABLE_ENV}={pending[0].name if pending else 'NAME'})"
        ) from exc


def _check_pending(pm: pluggy.PluginManager) -> None:
    """pluggy's check_pending, reported with the plugin's name and the nearest hook."""
    try:
        pm.check_pending()
    except pluggy.PluginValidationError as exc:
        name = pm.get_name(exc.plugin) or repr(exc.plugin)
        callers = pm.get_hookcallers(exc.plugin) or []
        unknown = sorted(hc.name for hc in callers if not hc.has_spec())
        known = sorted(hookspecs.HOOK_KINDS)
        hints = "; ".join(f"unknown hook {h!r}{suggest(h, known)}" for h in unknown)
        raise PluginError(
            f"plugin {name!r}: {hints or _one_line(exc)} (tauframe hooks: {', '.join(known)})"
        ) from None


def _one_line(exc: BaseException) -> str:
    return "; ".join(line.strip() for line in str(exc).splitlines() if line.strip())
