"""Signed tau from the radial flow: tau = (r . r) / (r . dr/dt).

Only the flow component along r carries time-to-transit: for translation along the
optical axis dr/dt = r v / Z, so (r . r) / (r . dr/dt) = Z / v, and the tangential
component (noise, residual rotation) does not inflate the speed as it does in
|r| / |dr/dt|. The sign survives: a receding feature (dr/dt pointing towards the
centre) gets a negative tau, i.e. minus the time since it was at the camera.

The default ``midpoint`` form takes r_mid = (r0 + r1) / 2 with the flow
(r1 - r0) / dt of the same interval: (Z0 + Z1) / (2 v), the exact tau at the
interval's midpoint time, where the forward form r1 is one whole frame late
(Z0 / v). See :func:`tauframe.core.geometry.flow_terms` for derotation.

``negative: drop`` (default) removes negative values before they reach a ROI: a
steering law reads tau as the time until a feature is reached, and a mixture of
signs in one region (features behind the focus of expansion, or flow noise near
it, where r . dr/dt is about zero and changes sign) makes its mean meaningless.
They are counted in ``n_dropped``. ``keep`` is for analysis, e.g. detecting that the
camera is backing away.
"""

from __future__ import annotations

from typing import ClassVar, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from tauframe.core.geometry import flow_terms
from tauframe.core.types import CameraModel, FloatArray, Flow, TauField
from tauframe.extend.hookspecs import Register, hookimpl

from .magnitude import keep


class RadialConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    centre: Literal["principal_point", "image_centre"] = Field(
        "principal_point", description="r from here; the paper used the image centre"
    )
    form: Literal["forward", "midpoint"] = Field(
        "midpoint", description="r at the interval's midpoint (unbiased) or the current point"
    )
    derotate: bool = Field(False, description="subtract rotational flow when omega is known")
    negative: Literal["drop", "keep"] = Field(
        "drop", description="negative tau (receding, behind the focus of expansion)"
    )
    min_flow_px_s: float = Field(
        1e-6, ge=0.0, description="features with a slower radial flow are dropped"
    )


class RadialTau:
    name: ClassVar[str] = "radial"
    Config: ClassVar[type[BaseModel]] = RadialConfig

    def __init__(self, config: RadialConfig) -> None:
        self.config = config

    def estimate(self, flow: Flow, camera: CameraModel, omega: FloatArray | None) -> TauField:
        c = self.config
        r, v = flow_terms(flow, camera, c.centre, c.form, omega if c.derotate else None)
        rr = np.einsum("ij,ij->i", r, r)
        rv = np.einsum("ij,ij->i", r, v)
        with np.errstate(divide="ignore", invalid="ignore"):
            tau = rr / rv
            radial_speed = np.abs(rv) / np.sqrt(rr)
        ok = keep(tau, radial_speed, c.min_flow_px_s)
        if c.negative == "drop":
            ok &= tau > 0
        return TauField(flow.ids[ok], flow.points[ok], tau[ok], int((~ok).sum()))


@hookimpl
def register_tau(register: Register) -> None:
    register(RadialTau)
