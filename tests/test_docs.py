"""The documentation names only things that exist.

Modules move (the subpackage cut, the CLI split); a page that still points at the
old place misleads every reader. These checks are cheap: every repository path
(``tauframe/core/stages.py``, ``tests/io/test_runlog.py``, ``configs/demo.yaml``),
every relative Markdown link and every dotted tauframe name
(``tauframe.extend.manager``, ``tauframe.testing.check_stage``) in the Markdown
pages must resolve, and the README's plugin section must list the whole public API.
Nothing is imported except ``tauframe`` itself (whose names resolve lazily).
"""

from __future__ import annotations

import ast
import re
from functools import cache
from pathlib import Path

import pytest

import tauframe

ROOT = Path(__file__).resolve().parents[1]
PAGES = sorted(
    {
        *ROOT.glob("*.md"),
        *ROOT.glob("docs/*.md"),
        *ROOT.glob("benchmarks/*.md"),
        *ROOT.glob("examples/*/*.md"),
    }
)
#: repository folders whose paths a page may mention
TOPS = ("tauframe", "tests", "plugins", "benchmarks", "configs", "examples", "docs")
PATH = re.compile(rf"(?<![\w./-])((?:{'|'.join(TOPS)})/[\w.+/-]*)")
DOTTED = re.compile(r"(?<![\w./-])tauframe(?:\.[A-Za-z_]\w*)+")
LINK = re.compile(r"\]\(([^)\s#]+)(?:#[^)]*)?\)")
#: made-up paths a page uses on purpose (an error message's example config)
ILLUSTRATIONS = frozenset({"configs/x.yaml"})


def _placeholder(path: str) -> bool:
    """``configs/ablations/NAME.yaml``, ``tests/ros/test_ros_*.py``: a pattern, not a path."""
    return any(c in path for c in "*<>{}") or any(
        part.isupper() for part in re.split(r"[/.]", path)
    )


def mentioned_paths(text: str) -> list[str]:
    """Repository paths in ``text``: files (with a suffix) and folders (ending in /)."""
    found = []
    for match in PATH.finditer(text):
        path = match.group(1).rstrip(".,;:")
        name = path.rstrip("/").rsplit("/", 1)[-1]
        if (path.endswith("/") or "." in name) and not _placeholder(path):
            found.append(path)
    return found


def module_file(dotted: str) -> Path | None:
    """The source file of a tauframe module (``tauframe.plugins`` is ``plugins/``)."""
    parts = dotted.split(".")
    if parts[:2] == ["tauframe", "plugins"]:
        parts = parts[1:]
    base = ROOT.joinpath(*parts)
    for candidate in (base.with_suffix(".py"), base / "__init__.py"):
        if candidate.is_file():
            return candidate
    return None


@cache
def top_level_names(path: Path) -> frozenset[str]:
    """What a module defines or imports at top level, and its string constants
    (``__all__`` and the lazy export table of ``tauframe/__init__.py``)."""
    tree = ast.parse(path.read_text())
    names: set[str] = set()
    for node in tree.body:
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            names.add(node.name)
        elif isinstance(node, ast.Assign | ast.AnnAssign):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            names.update(t.id for t in targets if isinstance(t, ast.Name))
        elif isinstance(node, ast.Import | ast.ImportFrom):
            names.update((a.asname or a.name).split(".")[0] for a in node.names)
    names.update(
        n.value for n in ast.walk(tree) if isinstance(n, ast.Constant) and isinstance(n.value, str)
    )
    return frozenset(names)


def dotted_problem(dotted: str) -> str | None:
    """Why ``tauframe.x.y[.name]`` does not name a module (or a name in one)."""
    parts = dotted.split(".")
    for n in range(len(parts), 0, -1):
        path = module_file(".".join(parts[:n]))
        if path is None:
            continue
        if n == len(parts) or parts[n] in top_level_names(path):
            return None
        return f"{'.'.join(parts[:n])} has no {parts[n]!r}"
    return "no such module"  # pragma: no cover - 'tauframe' itself always resolves


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_paths_in_the_docs_exist(page: Path) -> None:
    text = page.read_text()
    missing = [
        p for p in mentioned_paths(text) if p not in ILLUSTRATIONS and not (ROOT / p).exists()
    ]
    for target in LINK.findall(text):
        if not re.match(r"[a-z]+:", target) and not (page.parent / target).exists():
            missing.append(f"link {target}")
    assert not missing, f"{page.relative_to(ROOT)} names what does not exist: {missing}"


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_dotted_tauframe_names_in_the_docs_resolve(page: Path) -> None:
    text = page.read_text()
    wrong = {d: why for d in DOTTED.findall(text) if (why := dotted_problem(d)) is not None}
    assert not wrong, f"{page.relative_to(ROOT)}: {wrong}"


def test_the_checks_catch_a_stale_name() -> None:
    text = (
        "see `tauframe/cli/commands.pyx`, tests/ros/test_ros_*.py and configs/ablations/NAME.yaml"
    )
    assert mentioned_paths(text) == ["tauframe/cli/commands.pyx"]
    assert mentioned_paths("published on /tauframe/tau and tauframe/OpenCV versions") == []
    assert dotted_problem("tauframe.extend.manager.build_plugin_manager") is None
    assert dotted_problem("tauframe.plugins.detectors.orb") is None
    assert dotted_problem("tauframe.Command") is None
    assert dotted_problem("tauframe.extend.manager.no_such_function") is not None


def plugin_section() -> str:
    readme = (ROOT / "README.md").read_text()
    start = readme.index("## Writing a plugin")
    end = readme.find("\n## ", start + 1)
    return readme[start : end if end != -1 else None]


def test_readme_plugin_section_lists_the_public_api() -> None:
    """Every name of ``tauframe.__all__`` is shown where plugin authors read."""
    section = plugin_section()
    missing = [n for n in tauframe.__all__ if f"`{n}`" not in section and n != "__version__"]
    assert not missing, f"README's 'Writing a plugin' does not list {missing}"
