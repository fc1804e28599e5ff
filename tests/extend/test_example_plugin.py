"""The third-party example plugin, installed for real with pip and used by name."""

from __future__ import annotations

import csv
import importlib
import shutil
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "tauframe-example-controller"
MODULE = EXAMPLE / "src" / "tauframe_example_controller" / "__init__.py"
TAUFRAME = Path(sys.executable).with_name("tauframe")
DISTRIBUTION = "tauframe-example-controller"


def pip(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "pip", "--disable-pip-version-check", *args],
        capture_output=True,
        text=True,
        timeout=300,
    )


@pytest.fixture
def installed_example(tmp_path: Path) -> Iterator[str]:
    """pip-installs a copy of the example (a build writes into its source folder) and
    uninstalls it afterwards, so other tests' registries never see it."""
    src = shutil.copytree(
        EXAMPLE, tmp_path / EXAMPLE.name, ignore=shutil.ignore_patterns("build", "*.egg-info")
    )
    done = pip("install", "--no-deps", "--no-build-isolation", "--no-index", str(src))
    assert done.returncode == 0, done.stdout + done.stderr
    try:
        yield DISTRIBUTION
    finally:
        gone = pip("uninstall", "--yes", DISTRIBUTION)
        assert gone.returncode == 0, gone.stdout + gone.stderr


def test_example_plugin_is_a_separate_distribution_in_the_tauframe_group() -> None:
    tomllib = pytest.importorskip("tomllib")
    project = tomllib.loads((EXAMPLE / "pyproject.toml").read_text())["project"]
    (entry,) = project["entry-points"]["tauframe"].items()
    assert entry == ("example-controller", "tauframe_example_controller")
    assert project["name"] == DISTRIBUTION


def test_example_plugin_readme_shows_the_shipped_code() -> None:
    """The README's "Writing a plugin" code is the example's code, so it cannot rot."""
    readme = (ROOT / "README.md").read_text()
    assert MODULE.read_text() in readme
    assert (EXAMPLE / "pyproject.toml").read_text().split("[project.entry-points.tauframe]")[
        1
    ].strip() in readme


def test_example_plugin_passes_the_conformance_checks(monkeypatch: pytest.MonkeyPatch) -> None:
    from tauframe.testing import check_stage

    monkeypatch.syspath_prepend(str(EXAMPLE / "src"))
    module = importlib.import_module("tauframe_example_controller")
    try:
        check_stage("controller", module.ProportionalCentering)
    finally:
        sys.modules.pop("tauframe_example_controller", None)


@pytest.mark.slow
def test_example_plugin_installed_with_pip_runs_by_name(
    installed_example: str, tmp_path: Path
) -> None:
    listing = subprocess.run([str(TAUFRAME), "plugins"], capture_output=True, text=True)
    assert listing.returncode == 0, listing.stderr
    line = next(ln for ln in listing.stdout.splitlines() if "proportional_centering" in ln)
    for word in ("controller", installed_example, "0.1.0", "example-controller"):
        assert word in line

    out = tmp_path / "run"
    done = subprocess.run(
        [str(TAUFRAME), "run", str(EXAMPLE / "centering.yaml"), "--out", str(out), "--quiet"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    with (out / "frames.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 30
    steered = [r for r in rows if r["law"] == "centering"]
    assert len(steered) >= 25
    both = [r for r in steered if r["tau_l"] and r["tau_r"]]
    assert len(both) >= 20
    for r in both:  # the plugin's law, k = 2, max_u = 1 (centering.yaml)
        tl, tr = float(r["tau_l"]), float(r["tau_r"])
        expected = max(-1.0, min(1.0, 2.0 * (tl - tr) / (tl + tr)))
        assert float(r["u"]) == pytest.approx(expected, rel=2e-3, abs=1e-4)
    assert any(abs(float(r["u"])) > 0.01 for r in both)  # it does steer
