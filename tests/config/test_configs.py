"""Every shipped config validates (validation never opens the platform) and round-trips."""

from __future__ import annotations

from pathlib import Path

import pytest

from tauframe.config.loader import read_yaml
from tauframe.config.model import dump, load
from tauframe.core.pipeline import Pipeline
from tauframe.experiments.sweepfile import is_sweep_file
from tauframe.extend.registry import Registry

ROOT = Path(__file__).resolve().parents[2]


def _pipeline_config(path: Path) -> bool:
    """Sweep files (tests/experiments/test_sweep.py) and world files are not pipeline configs."""
    return not is_sweep_file(path) and "walls" not in read_yaml(path)


CONFIGS = sorted(p for p in (ROOT / "configs").rglob("*.yaml") if _pipeline_config(p))


def test_configs_folder_is_not_empty() -> None:
    assert {"demo.yaml", "replay_kitti.yaml"} <= {p.name for p in CONFIGS}


@pytest.mark.parametrize("path", CONFIGS, ids=[str(p.relative_to(ROOT)) for p in CONFIGS])
def test_configs_shipped_config_validates_and_round_trips(
    path: Path, registry: Registry, tmp_path: Path
) -> None:
    config = load(path, registry)
    Pipeline.check_only(config, registry, str(path))
    saved = tmp_path / path.name
    saved.write_text(dump(config))
    assert load(saved, registry) == config
