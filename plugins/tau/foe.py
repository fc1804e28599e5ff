"""The focus of expansion (FOE) of the translational flow, as a tau centre.

tau = |r| / |dr/dt| needs r measured from the point the translational flow
radiates from. That is the principal point only when the camera moves along its
optical axis; a camera mounted a little off the direction of travel, a car's
heading during a turn or pitching over a bump moves it, and near it, where r is
small, a centre that is off by a few pixels biases tau the most (the centre ROI).

Each feature's derotated flow v at p lies on a line through the FOE e, so
n . (e - p) = 0 with n the unit normal of v. :func:`estimate_foe` intersects these
lines robustly: RANSAC over pairs of lines (inliers: the angle between v and
p - e below ``inlier_deg``, all expanding or all contracting), then a least-squares
refit on the inliers that minimises the angular residuals (n . (e - p) / |p - e|,
each weighted by the inverse of their spread) with a prior (``prior_px``: its
standard deviation). With too few moving
features or too few inliers (a camera that only rotates, a frame of noise), or a
result far from the principal point, it falls back to the prior.

One frame's FOE is noisy: a residual rotation of a twentieth of a degree moves the
lines of the far, slow features by degrees. The direction of travel changes
slowly, so :class:`FoeCentre` smooths it over frames (``smoothing``) and uses the
smoothed value as the next frame's prior; the first prior is the principal point.
On kitti_turn_seq (derotated with the poses' angular velocity) this puts the
centre 8.0 px (median over frames) from the image of the poses' translation
direction, where the principal point is 11.9 px off (that direction, from ~1 m of
travel per frame, is itself uncertain by a few pixels).

Where the platform measures the camera's velocity (``Frame.velocity``: odometry,
visual odometry, a replay's poses), ``source: velocity`` takes its image as the FOE
(the flow's FOE on frames without one, or where it points sideways or backwards),
and ``source: velocity_prior`` uses it as the prior of the flow's estimate.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from tauframe.core.geometry import Centre, Form, centre_point, flow_terms, image_of_direction
from tauframe.core.types import CameraModel, FloatArray, Flow, Frame


class FoeSettings(BaseModel):
    """How ``centre: foe`` finds the focus of expansion."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    inlier_deg: float = Field(
        2.0, gt=0.0, lt=90.0, description="a feature whose flow points more than this off e is out"
    )
    min_flow_px: float = Field(
        2.0, ge=0.0, description="features that moved less than this (px per frame) are not used"
    )
    min_features: int = Field(20, ge=2, description="fewer moving features: the prior")
    min_inlier_fraction: float = Field(
        0.5, gt=0.0, le=1.0, description="fewer inliers than this fraction: the prior"
    )
    prior_px: float = Field(
        30.0, gt=0.0, description="standard deviation of the prior (px): the last FOE"
    )
    max_offset: float = Field(
        0.5,
        gt=0.0,
        description="an FOE further than this many image widths from the principal point:"
        " the prior",
    )
    smoothing: float = Field(
        0.3, gt=0.0, le=1.0, description="weight of a new frame's FOE (1: no memory)"
    )
    iterations: int = Field(100, ge=1, description="RANSAC hypotheses (seeded: reproducible)")
    source: Literal["flow", "velocity", "velocity_prior"] = Field(
        "flow",
        description="flow: from the flow lines; velocity: the image of the frame's measured"
        " velocity (odometry), the flow's FOE where it is unknown; velocity_prior: the"
        " flow's FOE with that image as its prior",
    )
    min_forward: float = Field(
        0.3,
        gt=0.0,
        le=1.0,
        description="use the velocity only when its forward share (v_z / |v|) is at least"
        " this (a camera moving sideways or backing has no FOE near the image)",
    )


class CentreConfig(BaseModel):
    """Where a tau stage measures r from, and which features agree with it."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    centre: Literal["principal_point", "image_centre", "foe", "pan"] = Field(
        "principal_point",
        description="r from here; the paper used the image centre; foe: the focus of"
        " expansion of the (derotated) flow, principal point as prior and fallback;"
        " pan: where the body heads in a camera on a pan joint (docs/gaze.md)",
    )
    foe: FoeSettings = Field(default_factory=FoeSettings, description="centre: foe")
    derotate: bool = Field(False, description="subtract rotational flow when omega is known")
    reject_deg: float | None = Field(
        None,
        gt=0.0,
        lt=180.0,
        description="drop features whose derotated flow points more than this off the"
        " radial direction about the centre (moving objects, bad tracks; in n_dropped)",
    )
    derotation: Literal["linear", "exact"] = Field(
        "linear",
        description="linear: subtract the rotational flow at the interval's midpoint;"
        " exact: turn the previous position's ray by the interval's rotation (2-3 % of"
        " tau apart at 2.5 deg per frame)",
    )
    at: Literal["interval", "frame"] = Field(
        "interval",
        description="interval: the tau of the flow's own time (forward form: the previous"
        " frame's, midpoint: the interval's middle); frame: moved to the current frame"
        " (minus dt, or dt / 2), the time a steering law acts at",
    )


def estimate_foe(
    points: FloatArray,
    v: FloatArray,
    prior: FloatArray,
    s: FoeSettings,
    dt: float = 1.0,
    width: float = 1.0,
    anchor: FloatArray | None = None,
) -> tuple[FloatArray, bool]:
    """The FOE of flow ``v`` (px/s) at ``points``, and whether it was found (else the
    ``prior``). ``dt`` turns ``min_flow_px`` into a speed; an FOE further than
    ``max_offset * width`` from ``anchor`` (default: the prior) is not believed."""
    speed = np.hypot(v[:, 0], v[:, 1])
    moving = np.isfinite(speed) & (speed * dt > s.min_flow_px)
    p, u = points[moving], v[moving] / speed[moving, None]
    if len(p) < s.min_features:
        return prior, False
    n = np.stack([-u[:, 1], u[:, 0]], axis=1)  # unit normals of the flow lines
    best, best_in = prior, _inliers(p, u, prior, s)
    rng = np.random.default_rng(0)
    pairs = rng.integers(0, len(p), size=(s.iterations, 2))
    for i, j in pairs:
        A = np.stack([n[i], n[j]])
        if i == j or abs(float(np.linalg.det(A))) < 1e-3:
            continue  # parallel lines cross nowhere useful
        e = np.linalg.solve(A, np.array([n[i] @ p[i], n[j] @ p[j]]))
        inl = _inliers(p, u, e, s)
        if inl.sum() > best_in.sum():
            best, best_in = e, inl
    if best_in.sum() < max(s.min_inlier_fraction * len(p), 2):
        return prior, False
    e = best
    for _ in range(3):  # angular least squares: weights 1 / |p - e|, refreshed
        d = np.maximum(np.linalg.norm(p[best_in] - e, axis=1), 1.0)
        A = n[best_in] / d[:, None]
        b = np.einsum("ij,ij->i", n[best_in], p[best_in]) / d
        # the angles' own spread weighs them against the prior (radians; floor 0.05 deg)
        sigma = max(float(np.sqrt(np.mean((A @ e - b) ** 2))), 1e-3)
        A = np.vstack([A / sigma, np.eye(2) / s.prior_px])
        b = np.concatenate([b / sigma, prior / s.prior_px])
        e = np.linalg.lstsq(A, b, rcond=None)[0]
    anchor = prior if anchor is None else anchor
    if not np.isfinite(e).all() or np.linalg.norm(e - anchor) > s.max_offset * width:
        return prior, False
    found: FloatArray = e
    return found, True


def _inliers(p: FloatArray, u: FloatArray, e: FloatArray, s: FoeSettings) -> np.ndarray:
    """Features whose flow direction points along p - e (expanding) or along e - p
    (contracting), whichever is the larger group."""
    rel = p - e
    dist = np.maximum(np.linalg.norm(rel, axis=1), 1e-9)
    cos = np.einsum("ij,ij->i", rel, u) / dist
    limit = math.cos(math.radians(s.inlier_deg))
    out: np.ndarray = cos > limit if (cos > limit).sum() >= (cos < -limit).sum() else cos < -limit
    return out


class FoeCentre:
    """The tau centre of one estimator: a fixed point, or (``foe``) the smoothed focus
    of expansion, which is why it keeps state between frames."""

    def __init__(self, centre: str, settings: FoeSettings, exact: bool = False) -> None:
        self.centre = centre
        self.settings = settings
        self.exact = exact  # derotation: exact
        self.foe: FloatArray | None = None  # the FOE used for the last frame
        self.velocity: FloatArray | None = None  # the frame's measured velocity, if given
        self.pan: float | None = None  # centre: pan, the joint's angle at this frame

    def terms(
        self, flow: Flow, camera: CameraModel, form: Form, omega: FloatArray | None
    ) -> tuple[FloatArray, FloatArray]:
        """:func:`~tauframe.core.geometry.flow_terms` with ``centre: foe`` too: r from
        the FOE of the (derotated) flow, the principal point as first prior and
        fallback; or (``source``) from the image of the measured velocity."""
        fixed: Centre = "image_centre" if self.centre == "image_centre" else "principal_point"
        r, v = flow_terms(flow, camera, fixed, form, omega, self.exact)
        if self.centre == "pan" and self.pan is not None:
            # a camera panned left of the body sees the body's heading to the right
            return r - np.array([camera.fx * math.tan(self.pan), 0.0]), v
        if self.centre != "foe" or not len(flow):
            return r, v
        s = self.settings
        pp = centre_point(camera, "principal_point")
        heading = self.heading(camera, pp)
        if s.source == "velocity" and heading is not None:
            self.foe = heading  # measured: no smoothing, no flow needed
            return r + (pp - heading), v
        prior = pp if self.foe is None else self.foe
        if s.source == "velocity_prior" and heading is not None:
            prior = heading
        # points on the flow lines: exactly derotated, p1 (or (p0' + p1) / 2) in the
        # current frame's orientation; linearly, the interval's midpoint
        mid = r + pp if self.exact else (flow.points0 + flow.points) / 2.0
        got, found = estimate_foe(mid, v, prior, s, flow.dt or 1.0, float(camera.width), pp)
        if found:
            self.foe = got if self.foe is None else (1 - s.smoothing) * self.foe + s.smoothing * got
        elif heading is not None:
            self.foe = heading
        foe = self.foe if self.foe is not None else pp
        return r + (pp - foe), v

    def heading(self, camera: CameraModel, pp: FloatArray) -> FloatArray | None:
        """The image of the measured velocity, if there is one, it points forward
        (``min_forward``) and it lies within ``max_offset`` image widths of ``pp``."""
        vel, s = self.velocity, self.settings
        if vel is None or not np.isfinite(vel).all():
            return None
        speed = float(np.linalg.norm(vel))
        if speed <= 0 or float(vel[2]) < s.min_forward * speed:
            return None
        e = image_of_direction(vel, camera)
        if e is None or np.linalg.norm(e - pp) > s.max_offset * camera.width:
            return None
        return e


def consistent(r: FloatArray, v: FloatArray, dt: float, reject_deg: float | None) -> np.ndarray:
    """Features whose (derotated) flow agrees with the translational field about the
    centre: pointing along r (or all along -r, for a receding camera) within
    ``reject_deg``. A moving object or a bad track points elsewhere; features that
    moved less than a pixel cannot be judged and are kept. None: keep all."""
    ok = np.ones(len(r), dtype=bool)
    if reject_deg is None or not len(r):
        return ok
    norm = np.hypot(r[:, 0], r[:, 1]) * np.hypot(v[:, 0], v[:, 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        cos = np.einsum("ij,ij->i", r, v) / norm
    judged = np.isfinite(cos) & (np.hypot(v[:, 0], v[:, 1]) * (dt or 1.0) > 1.0)
    limit = math.cos(math.radians(reject_deg))
    sign = 1.0 if (cos[judged] > 0).sum() >= (cos[judged] < 0).sum() else -1.0
    ok[judged] = sign * cos[judged] > limit
    return ok


class Centred:
    """What both tau stages share: the config, and r and v from their centre (the
    FOE's state lives here, one per stage and run)."""

    observe: Callable[[Frame], None]  # only where the centre needs the frame

    def __init__(self, config: CentreConfig) -> None:
        self.config = config
        self.centre = FoeCentre(config.centre, config.foe, config.derotation == "exact")
        # the pipeline calls observe(frame) only on a stage that has it; a stage that
        # reads the frame is one the conformance checks treat as such, so the attribute
        # exists only where the config needs the frame
        if config.centre == "foe" and config.foe.source != "flow":
            self.observe = self._observe_velocity
        elif config.centre == "pan":
            self.observe = self._observe_pan

    def _observe_velocity(self, frame: Frame) -> None:
        self.centre.velocity = frame.velocity

    def _observe_pan(self, frame: Frame) -> None:
        """``centre: pan`` reads the pan joint's encoder (``Frame.motion.pan``): with the
        camera turned by it, the body's translation images fx tan(pan) off centre."""
        self.centre.pan = frame.motion.pan if frame.motion is not None else None

    def terms(
        self, flow: Flow, camera: CameraModel, omega: FloatArray | None, form: Form
    ) -> tuple[FloatArray, FloatArray]:
        derotate = omega if self.config.derotate else None
        return self.centre.terms(flow, camera, form, derotate)

    def lag(self, form: Form, dt: float) -> float:
        """How much older than the current frame the flow's tau is (``at: frame``
        subtracts it). A forward difference r1 dt / (r1 - r0) is Z0 / v, the previous
        frame's tau, and the midpoint form (Z0 + Z1) / (2 v), the interval's middle;
        at a constant approach tau falls by one second per second, so the current
        frame's is that minus dt or dt / 2 (exact for a static point: the synthetic
        check in tests/plugins/test_tau_lag.py; on kitti_turn_seq the forward form
        read 1.034x in fl, 1.011x in c on noise-free flows from the poses)."""
        if self.config.at == "interval":
            return 0.0
        return dt if form == "forward" else dt / 2.0
