"""Shared fixtures: registries built from the installed entry points, shared data."""

from __future__ import annotations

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
