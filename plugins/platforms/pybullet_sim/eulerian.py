"""Eulerian sensing: the ideal tau at fixed image points, straight from the geometry.

The paper contrasts Lagrangian sensing (tau of tracked features, what the
perception stages compute) with Eulerian sensing (tau at fixed places in the
image). With a simulator's truth the Eulerian tau is exact: tau = Z / v_forward
at every pixel of a grid, Z the metric depth along the optical axis. A config with
``tau: {type: eulerian}`` therefore runs the same ROIs, statistics, supervisor
and laws on ideal sensing — the ablation against perceived sensing.

Design: a tau stage gets ``(flow, camera, omega)``, not the frame, so this stage
also has the optional ``observe(frame)``, which Pipeline.perceive calls just before
``estimate`` (see tauframe.core.stages.TauEstimator). ``estimate`` without a fresh
``observe`` is an error rather than a silent reuse of an old frame's depth.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from tauframe.core.types import CameraModel, FloatArray, Flow, Frame, TauField
from tauframe.errors import UserError


class EulerianConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    step_px: int = Field(8, ge=1, description="grid pitch of the fixed sample points")
    max_depth_m: float = Field(50.0, gt=0.0, description="farther points are not features")


class EulerianTau:
    name: ClassVar[str] = "eulerian"
    Config: ClassVar[type[BaseModel]] = EulerianConfig

    def __init__(self, config: EulerianConfig) -> None:
        self.config = config
        self._frame: Frame | None = None
        self._grid: dict[tuple[int, int], tuple[FloatArray, np.ndarray]] = {}

    def observe(self, frame: Frame) -> None:
        self._frame = frame

    def _points(self, width: int, height: int) -> tuple[FloatArray, np.ndarray]:
        key = (width, height)
        if key not in self._grid:
            s = self.config.step_px
            ys, xs = np.mgrid[s // 2 : height : s, s // 2 : width : s]
            pts = np.stack([xs.ravel(), ys.ravel()], axis=1).astype(np.float64)
            self._grid[key] = (pts, np.arange(len(pts), dtype=np.int64))
        return self._grid[key]

    def estimate(self, flow: Flow, camera: CameraModel, omega: FloatArray | None) -> TauField:
        frame, self._frame = self._frame, None
        if frame is None:
            raise UserError(
                "tau.type eulerian: no frame observed before estimate(); it needs the"
                " frame's truth (Pipeline.perceive passes it through observe(frame))"
            )
        truth = frame.truth
        if truth is None or truth.depth is None:
            raise UserError(
                f"tau.type eulerian: frame {frame.index} has no depth truth;"
                " Eulerian sensing needs a simulator platform (pybullet, synthetic)"
            )
        pts, ids = self._points(camera.width, camera.height)
        v = truth.v_forward
        if v is None or v <= 1e-9:
            return TauField(ids[:0], pts[:0], np.zeros(0), 0)
        xi, yi = pts[:, 0].astype(int), pts[:, 1].astype(int)
        z = truth.depth[yi, xi]
        ok = np.isfinite(z) & (z > 0) & (z < self.config.max_depth_m)
        return TauField(ids[ok], pts[ok], z[ok] / v, int((~ok).sum()))
