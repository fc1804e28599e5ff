"""Eulerian (ideal) sensing: tau straight from the simulator's geometry."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from tauframe.plugins.platforms.pybullet_sim.eulerian import (
    EulerianConfig,
    EulerianTau,
)

from tauframe.config.loader import read_yaml
from tauframe.config.model import dump, validate
from tauframe.config.overrides import apply_overrides
from tauframe.core.pipeline import Pipeline
from tauframe.core.types import CameraModel, Flow, Frame, Truth
from tauframe.errors import UserError
from tauframe.extend.registry import Registry
from tauframe.io.runlog import RunLog

ROOT = Path(__file__).resolve().parents[3]
CAM = CameraModel.from_hfov(64, 48, 1.5)


def _frame(depth: Any, v: float | None, index: int = 3) -> Frame:
    image = np.zeros((48, 64), np.uint8)
    return Frame(index, 0.1, image, CAM, truth=Truth(v_forward=v, depth=depth))


def test_eulerian_needs_an_observed_frame() -> None:
    tau = EulerianTau(EulerianConfig())
    with pytest.raises(UserError, match=r"tau.type eulerian: no frame observed"):
        tau.estimate(Flow.empty(), CAM, None)
    tau.observe(_frame(None, 1.0, index=7))
    with pytest.raises(UserError, match=r"frame 7 has no depth truth"):
        tau.estimate(Flow.empty(), CAM, None)


def test_eulerian_tau_is_depth_over_speed_on_a_grid() -> None:
    depth = np.fromfunction(lambda y, x: 2.0 + 0.1 * x + 0.01 * y, (48, 64))
    depth[:10, :] = np.inf  # background: no features
    depth[40:, :] = 80.0  # beyond max_depth_m
    tau = EulerianTau(EulerianConfig(step_px=4, max_depth_m=50.0))
    tau.observe(_frame(depth, 0.5))
    field = tau.estimate(Flow.empty(), CAM, None)
    xi, yi = field.points[:, 0].astype(int), field.points[:, 1].astype(int)
    assert np.allclose(field.tau, depth[yi, xi] / 0.5)
    # grid rows 2, 6, ..., 46: 2 and 6 see background, 42 and 46 are too far
    assert set(np.unique(yi)) == set(range(10, 40, 4))
    assert len(field) == 16 * 8 and field.n_dropped == 16 * 4
    with pytest.raises(UserError, match=r"no frame observed"):
        tau.estimate(Flow.empty(), CAM, None)  # a frame is used once, never reused
    tau.observe(_frame(depth, 0.0))
    assert len(tau.estimate(Flow.empty(), CAM, None)) == 0  # standing still: no tau


@pytest.mark.sim
def test_eulerian_closed_loop_is_exact(registry: Registry, tmp_path: Path) -> None:
    """The corridor config with ideal sensing: every ROI reads its true tau, so the
    run's tau error is zero and the robot still reaches the goal."""
    data = read_yaml(ROOT / "configs" / "corridor.yaml")
    sets = [
        "tau={type: eulerian}",
        "platform.world.length_m=4.0",
        f"platform.cache_dir={tmp_path / 'cache'}",
    ]
    config: Any = validate(apply_overrides(data, sets, "t"), registry, "corridor.yaml")
    pipeline = Pipeline(config, registry)
    log = RunLog(tmp_path / "run", dump(config), config.rois, config.run.flush_s)
    pipeline.run(log)
    summary = log.close(dict(pipeline.platform.facts()), dict(pipeline.platform.metrics()), 0)
    assert summary["success"], summary
    assert summary["tau_rel_error_median"] == pytest.approx(0.0, abs=1e-9)
    assert summary["platform"]["type"] == "pybullet"
