"""The paper's tau: |r| / |dr/dt|, with r measured from a chosen centre.

For a camera translating along its optical axis a static point at depth Z moves
radially away from the focus of expansion (the principal point) with
|dr/dt| = |r| v / Z, so |r| / |dr/dt| = Z / v is its time-to-transit. A rotation adds
depth-free flow and moves the focus of expansion; with ``derotate`` and a known
angular velocity that flow is subtracted first (see
:func:`tauframe.core.geometry.flow_terms`), which puts the focus of expansion back at
the principal point. Being a ratio of magnitudes this tau is never negative, so a
receding feature looks like an approaching one; the ``radial`` estimator keeps
the sign.

``centre: foe`` measures r from the focus of expansion of the derotated flow
instead (:mod:`.foe`), and ``reject_deg`` drops features whose flow does not point
along r (moving objects, bad tracks); docs/perception.md has the measured effect
of each on real sequences.
"""

from __future__ import annotations

from typing import ClassVar, Literal

import numpy as np
from pydantic import BaseModel, Field

from tauframe.core.types import BoolArray, CameraModel, FloatArray, Flow, TauField
from tauframe.extend.hookspecs import Register, hookimpl

from .foe import CentreConfig, Centred, consistent


class MagnitudeConfig(CentreConfig):
    """The centre's fields (``centre``, ``foe``, ``derotate``, ``reject_deg``) come from
    :class:`.foe.CentreConfig`, shared with the other tau stage."""

    form: Literal["forward", "midpoint"] = Field(
        "forward", description="r at the current point (the paper) or the interval's midpoint"
    )
    min_flow_px_s: float = Field(1e-6, ge=0.0, description="slower features are dropped")


def field(
    flow: Flow, tau: FloatArray, r: FloatArray, v: FloatArray, ok: BoolArray, agree: BoolArray
) -> TauField:
    """The kept features' tau, with their r and (derotated) flow for a region-level ROI
    estimator; ``n_rejected``: the dropped ones that ``reject_deg`` rejected
    (inconsistent with the ego-motion), whatever else was wrong with them."""
    return TauField(
        flow.ids[ok], flow.points[ok], tau[ok], int((~ok).sum()), int((~agree).sum()), r[ok], v[ok]
    )


def keep(tau: FloatArray, speed: FloatArray, min_speed: float) -> BoolArray:
    """Finite tau of features faster than ``min_speed``; the rest (zero flow gives an
    infinite tau, r = 0 a tau of 0 that would read as an imminent collision) must
    never reach a ROI statistic."""
    ok: BoolArray = np.isfinite(tau) & (speed > min_speed) & (tau != 0)
    return ok


class MagnitudeTau(Centred):
    name: ClassVar[str] = "magnitude"
    Config: ClassVar[type[BaseModel]] = MagnitudeConfig
    config: MagnitudeConfig

    def estimate(self, flow: Flow, camera: CameraModel, omega: FloatArray | None) -> TauField:
        c = self.config
        r, v = self.terms(flow, camera, omega, c.form)
        speed = np.hypot(v[:, 0], v[:, 1])
        with np.errstate(divide="ignore", invalid="ignore"):
            tau = np.hypot(r[:, 0], r[:, 1]) / speed - self.lag(c.form, flow.dt)
        agree = consistent(r, v, flow.dt, c.reject_deg)
        ok = keep(tau, speed, c.min_flow_px_s) & agree
        if c.at == "frame":
            ok &= tau > 0  # passed during the interval (or noise): no time left to read
        return field(flow, tau, r, v, ok, agree)


@hookimpl
def register_tau(register: Register) -> None:
    register(MagnitudeTau)
