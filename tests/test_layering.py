"""The layering rule of docs/architecture.md, checked on the source.

Every module under ``tauframe/`` and ``plugins/`` (installed as ``tauframe.plugins``)
is parsed with :mod:`ast` — nothing is imported, so the check is fast and cannot be
fooled by import-time behaviour — and each import of a tauframe module is checked
against :data:`RULES`. Counted as imports: ``import x``, ``from x import y`` (with
relative imports resolved, and ``from pkg import mod`` read as the submodule ``mod``),
imports inside functions (the lazy imports that keep ``tauframe --help`` fast are
still dependencies), ``importlib.import_module("literal")``, and imports under
``if TYPE_CHECKING:``. The last are counted on purpose: a type-only import is still
a dependency of the design (the type checker must resolve it, and it is one step
from becoming a run-time import), and ``tauframe/__init__.py``'s lazy re-exports
are visible to a static reader only in its ``TYPE_CHECKING`` block.

The table lives here and only here; docs/architecture.md shows it in prose and a
test below checks that the page names every unit of it.
"""

from __future__ import annotations

import ast
import re
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
ANY = "tauframe"  # as a prefix in ``may``: any tauframe module
CLI = "tauframe.cli"
PLUGINS = "tauframe.plugins"


@dataclass(frozen=True)
class Rule:
    """What the modules of one unit may import from tauframe.

    A module's unit is the longest key of :data:`RULES` that is the module or a
    package above it. It may import its own unit, the bare package ``tauframe``
    (``__version__`` and the lazy public API), and what ``may`` names (a module and
    everything below it), minus what ``never`` names. ``why`` is the one line a
    violation prints.
    """

    may: tuple[str, ...]
    why: str
    never: tuple[str, ...] = ()


ALL_BUT_CLI = Rule((ANY,), "only the command line may import tauframe.cli", (CLI,))

#: unit -> rule. Two rules hold for every unit besides: nothing outside
#: tauframe.cli imports tauframe.cli, and nothing outside tauframe.plugins and
#: tauframe.doctor imports a built-in plugin (a command must not depend on one
#: plugin being installed; doctor checks the simulator's renderer by design).
RULES: dict[str, Rule] = {
    "tauframe": Rule(
        (
            "tauframe.errors",
            "tauframe.core.types",
            "tauframe.core.stages",
            "tauframe.config.settings",
            "tauframe.extend.hookspecs",
            "tauframe.testing",
        ),
        "the package root re-exports the plugin author's API and nothing else",
    ),
    "tauframe.errors": Rule((), "errors is the bottom layer: it imports nothing from tauframe"),
    "tauframe.core": Rule(
        ("tauframe.errors", "tauframe.config.settings", "tauframe.extend.registry"),
        "core (the per-frame loop) may import errors, config.settings and extend.registry",
    ),
    "tauframe.core.types": Rule(
        ("tauframe.errors", "tauframe.config.settings"),
        "core.types (read by every layer and plugin) may import only errors and config.settings",
    ),
    "tauframe.core.stages": Rule(
        ("tauframe.core.types", "tauframe.errors", "tauframe.config.settings"),
        "core.stages (the stage protocols) may import core.types, errors, config.settings",
    ),
    "tauframe.config": Rule(
        ("tauframe.errors", "tauframe.core.types", "tauframe.core.stages", "tauframe.extend"),
        "config may import errors, core.types, core.stages and extend",
    ),
    "tauframe.config.settings": Rule(
        (
            "tauframe.errors",
            "tauframe.config.base",
            "tauframe.config.faults",
            "tauframe.config.manoeuvre",
            "tauframe.config.gaze",
        ),
        "config.settings (the models core reads) may import only errors, config.base,"
        " config.faults, config.manoeuvre and config.gaze",
    ),
    "tauframe.config.gaze": Rule(
        ("tauframe.errors", "tauframe.config.base"),
        "config.gaze (the gaze model, re-exported by config.settings) may import only"
        " errors and config.base",
    ),
    "tauframe.config.manoeuvre": Rule(
        ("tauframe.errors", "tauframe.config.base"),
        "config.manoeuvre (the blind and commit models, re-exported by config.settings)"
        " may import only errors and config.base",
    ),
    "tauframe.config.faults": Rule(
        ("tauframe.errors", "tauframe.config.base"),
        "config.faults (the fault-injection models, re-exported by config.settings) may"
        " import only errors and config.base",
    ),
    "tauframe.config.base": Rule(
        ("tauframe.errors",), "config.base (the strict base model) may import only errors"
    ),
    "tauframe.extend": Rule(
        (
            "tauframe.errors",
            "tauframe.core.types",
            "tauframe.core.stages",
            "tauframe.config.settings",
        ),
        "extend may import errors, core.types, core.stages and config.settings",
    ),
    "tauframe.io": Rule(
        ("tauframe.errors", "tauframe.core", "tauframe.config", "tauframe.ros.convert"),
        "io may import errors, core, config and ros.convert",
    ),
    "tauframe.ros": Rule(
        ("tauframe.errors", "tauframe.core", "tauframe.config"),
        "ros (messages, conversions, DDS: what plugins and io build on) may import errors,"
        " core and config",
    ),
    "tauframe.ros.simbridge": Rule(
        (
            "tauframe.errors",
            "tauframe.core",
            "tauframe.config",
            "tauframe.extend",
            "tauframe.io",
            "tauframe.ros",
            "tauframe.session",
        ),
        "sim-bridge (a command) may import errors, core, config, extend, io, ros and session",
    ),
    "tauframe.analysis": Rule(
        ("tauframe.errors", "tauframe.core", "tauframe.config", "tauframe.extend", "tauframe.io"),
        "analysis may import errors, core, config, extend and io",
    ),
    "tauframe.experiments": ALL_BUT_CLI,
    "tauframe.session": Rule(
        (ANY,),
        "session (the run lifecycle that experiments build on) may import anything but"
        " cli and experiments",
        (CLI, "tauframe.experiments"),
    ),
    "tauframe.doctor": ALL_BUT_CLI,
    "tauframe.testing": Rule(
        ("tauframe.errors", "tauframe.core", "tauframe.config", "tauframe.extend"),
        "testing (part of the plugin API) may import errors, core, config and extend",
    ),
    "tauframe.cli": Rule((ANY,), "the command line may import anything"),
    PLUGINS: Rule(
        (
            "tauframe.errors",
            "tauframe.core",
            "tauframe.config",
            "tauframe.extend",
            "tauframe.io.datafiles",
            "tauframe.ros",
        ),
        "a plugin may import the tauframe API, errors, core, config, extend, io.datafiles,"
        " ros (not ros.simbridge) and its own group of plugins",
        (PLUGINS, "tauframe.ros.simbridge"),
    ),
}


@dataclass(frozen=True)
class Source:
    """One module of the tree: its dotted name, whether it is a package, its text."""

    module: str
    path: Path
    is_package: bool


def module_name(path: Path) -> tuple[str, bool]:
    """``tauframe/core/types.py`` -> ``tauframe.core.types``; ``plugins/`` is
    installed as ``tauframe.plugins``."""
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[0] == "plugins":
        parts = ["tauframe", *parts]
    is_package = parts[-1] == "__init__"
    if is_package:
        parts = parts[:-1]
    return ".".join(parts), is_package


def sources() -> list[Source]:
    found = []
    for top in ("tauframe", "plugins"):
        for path in sorted((ROOT / top).rglob("*.py")):
            name, is_package = module_name(path)
            found.append(Source(name, path, is_package))
    return found


SOURCES = sources()
MODULES = frozenset(s.module for s in SOURCES)


def _is_tauframe(name: str) -> bool:
    return name == "tauframe" or name.startswith("tauframe.")


def imports_of(
    text: str, module: str, is_package: bool, modules: frozenset[str] = MODULES
) -> Iterator[tuple[str, int]]:
    """The tauframe modules ``text`` (the source of ``module``) imports, with lines."""
    package = module if is_package else module.rpartition(".")[0]
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if _is_tauframe(alias.name):
                    yield alias.name, node.lineno
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                target = ".".join([*base, *([node.module] if node.module else [])])
            else:
                target = node.module or ""
            if not _is_tauframe(target):
                continue
            for alias in node.names:  # `from pkg import mod` imports the submodule
                sub = f"{target}.{alias.name}"
                yield (sub if sub in modules else target), node.lineno
        elif (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Attribute | ast.Name)
            and (node.func.attr if isinstance(node.func, ast.Attribute) else node.func.id)
            == "import_module"
            and node.args
            and isinstance(node.args[0], ast.Constant)
            and isinstance(node.args[0].value, str)
            and _is_tauframe(node.args[0].value)
        ):
            yield node.args[0].value, node.lineno


def _under(name: str, prefix: str) -> bool:
    return name == prefix or name.startswith(prefix + ".")


def unit_of(module: str) -> str | None:
    """The longest key of RULES that is ``module`` or a package above it."""
    units = [u for u in RULES if _under(module, u)]
    return max(units, key=len) if units else None


def home_of(module: str, unit: str) -> str:
    """What a module may always import: its unit; for a plugin, its own group
    (``tauframe.plugins.detectors``: the detectors share a helper module)."""
    if unit == PLUGINS:
        return ".".join(module.split(".")[:3])
    return unit


def problem(module: str, target: str) -> str | None:
    """Why ``module`` may not import ``target``, or None when it may."""
    unit = unit_of(module)
    if unit is None:
        return f"no layering rule covers {module}: add its unit to RULES"
    if _under(target, home_of(module, unit)) or target == "tauframe":
        return None
    if _under(target, CLI) and unit != CLI:
        return "nothing outside tauframe.cli imports tauframe.cli"
    if _under(target, PLUGINS) and unit not in (PLUGINS, "tauframe.doctor"):
        return "only doctor and the plugins themselves import tauframe.plugins"
    rule = RULES[unit]
    if any(_under(target, n) for n in rule.never) or not any(_under(target, m) for m in rule.may):
        return rule.why
    return None


def violations(
    text: str, module: str, is_package: bool = False, modules: frozenset[str] = MODULES
) -> list[str]:
    """One ``module imports target (line N): rule`` line per forbidden import."""
    found = []
    for target, line in dict.fromkeys(imports_of(text, module, is_package, modules)):
        why = problem(module, target)
        if why is not None:
            found.append(f"{module} imports {target} (line {line}): {why}")
    return found


def test_the_package_follows_the_layering_rule() -> None:
    found = [
        f"{s.path.relative_to(ROOT)}: {v}"
        for s in SOURCES
        for v in violations(s.path.read_text(), s.module, s.is_package)
    ]
    assert not found, "layering violations:\n" + "\n".join(found)


def test_every_unit_of_the_table_exists() -> None:
    """A unit left in RULES after its code moved would let a new module slip in."""
    stale = [u for u in RULES if not any(_under(m, u) for m in MODULES)]
    assert not stale, f"RULES names units with no module: {stale}"


def test_the_checker_flags_a_violation() -> None:
    """The check can fail: synthetic sources that break each kind of rule."""
    src = (
        "import numpy\n"
        "from tauframe.core.types import Frame\n"
        "def late():\n"
        "    from tauframe.cli import main\n"
        "    import tauframe.experiments.sweep\n"
    )
    assert violations(src, "tauframe.core.pipeline") == [
        "tauframe.core.pipeline imports tauframe.cli (line 4):"
        " nothing outside tauframe.cli imports tauframe.cli",
        "tauframe.core.pipeline imports tauframe.experiments.sweep (line 5): "
        + RULES["tauframe.core"].why,
    ]
    typing_only = (
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from ..io import runlog\n"
    )
    assert violations(typing_only, "tauframe.core.pipeline") == [
        "tauframe.core.pipeline imports tauframe.io.runlog (line 3): " + RULES["tauframe.core"].why
    ]
    dynamic = "import importlib\nimportlib.import_module('tauframe.analysis.plots')\n"
    assert len(violations(dynamic, "tauframe.io.runlog")) == 1
    plugin = "from tauframe.plugins.detectors.keypoints import allowed\n"
    assert violations(plugin, "tauframe.plugins.detectors.orb") == []
    assert len(violations(plugin, "tauframe.plugins.tau.magnitude")) == 1
    assert len(violations(plugin, "tauframe.analysis.evaltau")) == 1
    assert violations("from tauframe import errors\n", "tauframe.errors") == []  # own unit
    assert violations("import os\n", "tauframe.nowhere") == []  # imports nothing of tauframe
    assert violations("import tauframe.errors\n", "tauframe_x.y") == [
        "tauframe_x.y imports tauframe.errors (line 1): no layering rule covers tauframe_x.y:"
        " add its unit to RULES"
    ]


@pytest.mark.parametrize(
    ("text", "module", "is_package", "expected"),
    [
        ("from . import hookspecs", "tauframe.extend.manager", False, "tauframe.extend.hookspecs"),
        ("from .. import errors", "tauframe.core.types", False, "tauframe.errors"),
        ("from .types import Frame", "tauframe.core", True, "tauframe.core.types"),
        ("from .keypoints import allowed", "tauframe.plugins.detectors.orb", False,
         "tauframe.plugins.detectors.keypoints"),
        ("from tauframe import Command", "tauframe.plugins.x", False, "tauframe"),
        ("from tauframe import testing", "tauframe.plugins.x", False, "tauframe.testing"),
    ],
)  # fmt: skip
def test_relative_and_from_imports_resolve(
    text: str, module: str, is_package: bool, expected: str
) -> None:
    assert [t for t, _ in imports_of(text, module, is_package)] == [expected]


def test_architecture_page_shows_the_table() -> None:
    """docs/architecture.md's map names every unit and this test, so the prose and
    the checked table cannot drift apart unnoticed."""
    page = (ROOT / "docs" / "architecture.md").read_text()
    assert "tests/test_layering.py" in page
    missing = [u for u in RULES if not re.search(rf"`{re.escape(u)}`", page)]
    assert not missing, f"docs/architecture.md does not name {missing}"
