"""Shared fixtures: registries built from the installed entry points, shared data."""

from __future__ import annotations

import multiprocessing
from collections.abc import Iterator
from pathlib import Path

import pytest

from tauframe.extend.manager import build_plugin_manager
from tauframe.extend.registry import Registry, build_registry

ROOT = Path(__file__).resolve().parents[1]
SHARED_DATA = ROOT.parent / "shared" / "data"


@pytest.fixture(scope="session")
def registry() -> Registry:
    """Every stage installed through the ``tauframe`` entry-point group."""
    return build_registry(build_plugin_manager())


@pytest.fixture
def shared_data() -> Path:
    """``../shared/data``; tests using it skip where it is absent (a user's checkout)."""
    if not SHARED_DATA.is_dir():
        pytest.skip(f"real recorded data not present at {SHARED_DATA}")
    return SHARED_DATA


@pytest.fixture(autouse=True)
def no_worker_left_alive() -> Iterator[None]:
    """A test that leaves a multiprocessing child running fails here, rather than the
    whole run hanging at exit, where the interpreter joins every child it started (CI
    ran into its time limit that way after every test had passed)."""
    yield
    left = multiprocessing.active_children()
    for child in left:
        child.kill()
        child.join(5.0)
    assert not left, f"worker processes left alive: {[c.name for c in left]}"
