"""The plugin manager: entry points, the disable variable, misspelt hooks, load failures."""

from __future__ import annotations

import importlib
import sys
from importlib import metadata
from pathlib import Path
from typing import Any

import pytest
from support.distributions import fake_distribution

from tauframe.errors import PluginError
from tauframe.extend.hookspecs import hookimpl
from tauframe.extend.manager import DISABLE_ENV, GROUP, build_plugin_manager, disabled_plugins
from tauframe.extend.registry import build_registry

ROOT = Path(__file__).resolve().parents[2]


def test_manager_builtin_entry_points_are_those_in_pyproject() -> None:
    """The built-ins come through the `tauframe` group of tauframe's own metadata; a
    stale install (pyproject changed, not reinstalled) fails here, not in a user's run."""
    tomllib = pytest.importorskip("tomllib")
    declared = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["entry-points"]
    installed = {
        ep.name: ep.value
        for ep in metadata.entry_points(group=GROUP)
        if ep.dist is not None and ep.dist.name == "tauframe"
    }
    assert installed == declared[GROUP]
    for value in installed.values():
        assert value.startswith("tauframe.plugins."), value


def test_manager_misspelt_hook_is_a_plugin_error() -> None:
    class Plugin:
        @hookimpl
        def register_detector(self, register: Any) -> None: ...

    with pytest.raises(
        PluginError,
        match="plugin 'acme-typo': unknown hook 'register_detector'; "
        "did you mean 'register_detectors'",
    ):
        build_plugin_manager(autoload=False, plugins=[("acme-typo", Plugin())])


def test_manager_hookimpl_with_wrong_argument_is_one_line_plugin_error() -> None:
    class Plugin:
        @hookimpl
        def register_detectors(self, reg: Any) -> None: ...

    with pytest.raises(PluginError, match=r"plugin 'acme-args': .*'reg'") as exc:
        build_plugin_manager(autoload=False, plugins=[("acme-args", Plugin())])
    assert "\n" not in str(exc.value)


def test_manager_same_plugin_name_twice_is_a_plugin_error() -> None:
    orb = importlib.import_module("tauframe.plugins.detectors.orb")
    fast = importlib.import_module("tauframe.plugins.detectors.fast")
    with pytest.raises(PluginError, match=r"plugin 'acme': .*already registered"):
        build_plugin_manager(autoload=False, plugins=[("acme", orb), ("acme", fast)])


def test_manager_disabled_plugins_are_missing_from_the_registry(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    orb = importlib.import_module("tauframe.plugins.detectors.orb")
    monkeypatch.setenv(DISABLE_ENV, "tauframe-orb, tauframe-pyrlk acme-orb")
    assert disabled_plugins() == {"tauframe-orb", "tauframe-pyrlk", "acme-orb"}
    reg = build_registry(build_plugin_manager(plugins=[("acme-orb", orb)]))
    assert "orb" not in reg.names("detector")
    assert "pyrlk" not in reg.names("flow")
    assert "magnitude" in reg.names("tau")  # only what was named is skipped


def test_manager_without_autoload_holds_only_the_given_plugins() -> None:
    orb = importlib.import_module("tauframe.plugins.detectors.orb")
    reg = build_registry(build_plugin_manager(autoload=False, plugins=[("only-orb", orb)]))
    assert [(s.kind, s.name, s.plugin) for s in reg] == [("detector", "orb", "only-orb")]


def test_manager_fresh_manager_per_call() -> None:
    a, b = build_plugin_manager(), build_plugin_manager()
    assert a is not b
    assert {n for n, _ in a.list_name_plugin()} == {n for n, _ in b.list_name_plugin()}


def test_manager_entry_point_that_fails_to_import_names_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    fake_distribution(tmp_path, "acme-broken", {"acme-broken": "acme_no_such_module"})
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(
        PluginError,
        match=r"entry point 'acme-broken' \(acme_no_such_module\) of acme-broken 1.0 .*"
        r"ModuleNotFoundError.*TAUFRAME_DISABLE_PLUGINS=acme-broken",
    ):
        build_plugin_manager()
    monkeypatch.setenv(DISABLE_ENV, "acme-broken")
    assert "orb" in build_registry(build_plugin_manager()).names("detector")


def test_manager_third_party_entry_point_is_attributed_to_its_distribution(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    (tmp_path / "acme_detect.py").write_text(
        "from tauframe.plugins.detectors import orb\n"
        "from tauframe.extend.hookspecs import hookimpl\n"
        "class Orb2(orb.OrbDetector):\n"
        "    name = 'orb2'\n"
        "@hookimpl\n"
        "def register_detectors(register):\n"
        "    register(Orb2)\n"
    )
    fake_distribution(tmp_path, "acme-detect", {"acme-detect": "acme_detect"})
    monkeypatch.syspath_prepend(str(tmp_path))
    try:
        info = build_registry(build_plugin_manager()).get("detector", "orb2")
    finally:
        sys.modules.pop("acme_detect", None)
    assert (info.distribution, info.version, info.plugin) == ("acme-detect", "1.0", "acme-detect")
