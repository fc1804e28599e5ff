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
from pydantic import BaseModel, Field

from tauframe.core.types import BoolArray, CameraModel, FloatArray, Flow, TauField
from tauframe.extend.hookspecs import Register, hookimpl

from .foe import CentreConfig, Centred, consistent
from .magnitude import field, keep


class RadialConfig(CentreConfig):
    """The centre's fields (``centre``, ``foe``, ``derotate``, ``reject_deg``) come from
    :class:`.foe.CentreConfig`, shared with the other tau stage."""

    form: Literal["forward", "midpoint"] = Field(
        "midpoint", description="r at the interval's midpoint (unbiased) or the current point"
    )
    negative: Literal["drop", "keep"] = Field(
        "drop", description="negative tau (receding, behind the focus of expansion)"
    )
    min_flow_px_s: float = Field(
        1e-6, ge=0.0, description="features with a slower radial flow are dropped"
    )
    min_snr: float = Field(
        0.0,
        ge=0.0,
        description="drop features whose radial flow is below this many times the frame's"
        " tangential flow noise (robust spread); 0: keep all",
    )


class RadialTau(Centred):
    name: ClassVar[str] = "radial"
    Config: ClassVar[type[BaseModel]] = RadialConfig
    config: RadialConfig

    def estimate(self, flow: Flow, camera: CameraModel, omega: FloatArray | None) -> TauField:
        c = self.config
        r, v = self.terms(flow, camera, omega, c.form)
        rr = np.einsum("ij,ij->i", r, r)
        rv = np.einsum("ij,ij->i", r, v)
        with np.errstate(divide="ignore", invalid="ignore"):
            tau = rr / rv - self.lag(c.form, flow.dt)
            radial_speed = np.abs(rv) / np.sqrt(rr)
        agree = consistent(r, v, flow.dt, c.reject_deg)
        ok = keep(tau, radial_speed, c.min_flow_px_s) & agree
        if c.min_snr > 0 and len(flow):
            ok &= significant(r, v, rr, rv, c.min_snr)
        if c.negative == "drop":
            ok &= tau > 0
        return field(flow, tau, r, v, ok, agree)


def significant(
    r: FloatArray, v: FloatArray, rr: FloatArray, rv: FloatArray, min_snr: float
) -> BoolArray:
    """Features whose radial flow stands out of the frame's noise. A translational
    field is radial about its centre, so the tangential components (r x v / |r|) are
    what is left of tracking noise, rolling shutter and residual rotation; their
    robust spread (1.4826 MAD) is the noise floor a radial flow must exceed."""
    with np.errstate(divide="ignore", invalid="ignore"):
        norm = np.sqrt(rr)
        tangential = (r[:, 0] * v[:, 1] - r[:, 1] * v[:, 0]) / norm
        radial = rv / norm
    t = tangential[np.isfinite(tangential)]
    if not len(t):
        return np.zeros(len(r), dtype=bool)
    noise = 1.4826 * float(np.median(np.abs(t - np.median(t))))
    out: BoolArray = np.abs(radial) > min_snr * noise
    return out


@hookimpl
def register_tau(register: Register) -> None:
    register(RadialTau)
