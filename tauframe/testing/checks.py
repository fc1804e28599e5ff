"""The conformance checks of the per-frame stages: detector, flow, tau, rois, controller.

Each builds the stage as a pipeline does (:func:`.harness.build`) and feeds it
synthetic inputs with a known answer — a texture, the same texture shifted by
``SHIFT`` px, the flow of a pure approach with tau ``TAU_TRUE_S`` — checking what
the tracker, the tau field and the supervisor rely on without saying so.
"""

from __future__ import annotations

import math
from typing import Any

import cv2
import numpy as np
from pydantic import BaseModel

from tauframe.core.types import (
    CameraModel,
    Command,
    ControlState,
    Flow,
    Frame,
    Roi,
    RoiReading,
    TauField,
    Truth,
)

from .harness import HEIGHT, WIDTH, build, call, describe, fail, texture

SHIFT = (1.6, -0.8)  # px, the known motion check_flow asks a flow stage to recover
SHIFT_TOLERANCE_PX = 0.2
TAU_TRUE_S = 2.0


def _check_points(where: str, label: str, pts: Any, max_points: int) -> Any:
    if not isinstance(pts, np.ndarray):
        fail(where, f"{label} returned {type(pts).__name__}; expected a numpy array")
    if pts.ndim != 2 or pts.shape[1] != 2:
        fail(where, f"{label} returned shape {pts.shape}; expected (N, 2)")
    if not np.issubdtype(pts.dtype, np.floating):
        fail(where, f"{label} returned dtype {pts.dtype}; expected float")
    if not np.isfinite(pts).all():
        fail(where, f"{label} returned non-finite points")
    x, y = pts[:, 0], pts[:, 1]
    if len(pts) and ((x < 0) | (x >= WIDTH) | (y < 0) | (y >= HEIGHT)).any():
        fail(where, f"{label} returned points outside the {WIDTH}x{HEIGHT} image")
    if len(pts) > max_points:
        fail(where, f"{label} returned {len(pts)} points; max_points was {max_points}")
    return pts


def check_detector(cls: type[Any], config: BaseModel | None = None) -> None:
    """Shape, dtype, bounds, max_points, mask (by nearest pixel), no input mutation."""
    where = describe("detector", cls)
    det = build("detector", cls, config)
    image = texture()
    before = image.copy()
    got = call(where, "detect(image, None, 200)", det.detect, image, None, 200)
    pts = _check_points(where, "detect(image, None, 200)", got, 200)
    if len(pts) == 0:
        fail(where, "detect() found no point on a richly textured image")
    few = call(where, "detect(image, None, 10)", det.detect, image, None, 10)
    _check_points(where, "detect(image, None, 10)", few, 10)
    mask = np.zeros((HEIGHT, WIDTH), np.uint8)
    mask[:, WIDTH // 2 :] = 255
    got = call(where, "detect(image, mask, 200)", det.detect, image, mask, 200)
    half = _check_points(where, "detect(image, mask, 200)", got, 200)
    ix = np.rint(half[:, 0]).astype(int).clip(0, WIDTH - 1)
    iy = np.rint(half[:, 1]).astype(int).clip(0, HEIGHT - 1)
    bad = int((mask[iy, ix] == 0).sum())
    if bad:
        fail(where, f"detect() put {bad} of {len(half)} points where the mask is 0")
    if len(half) == 0:
        fail(where, "detect() found no point in the allowed half of the image")
    none = call(where, "detect(zero mask)", det.detect, image, np.zeros_like(mask), 200)
    if len(_check_points(where, "detect(image, zero mask, 200)", none, 200)):
        fail(where, f"detect() returned {len(none)} points under an all-zero mask")
    if not np.array_equal(image, before):
        fail(where, "detect() modified its input image")


def shifted_pair(shift: tuple[float, float] = SHIFT) -> tuple[Any, Any]:
    """A texture and the same texture moved by ``shift`` px (bilinear resampling)."""
    base = texture(11)
    m = np.array([[1.0, 0.0, shift[0]], [0.0, 1.0, shift[1]]])
    moved = cv2.warpAffine(base, m, (WIDTH, HEIGHT), flags=cv2.INTER_LINEAR)
    return base, moved


def check_flow(cls: type[Any], config: BaseModel | None = None) -> None:
    """Shapes, dtypes, empty input, no input mutation, and a pure shift recovered to
    within SHIFT_TOLERANCE_PX (median over the points it calls valid)."""
    where = describe("flow", cls)
    flow = build("flow", cls, config)
    base, moved = shifted_pair()
    margin = 24
    region = np.zeros_like(base)
    region[margin:-margin, margin:-margin] = 255
    corners = cv2.goodFeaturesToTrack(base, 100, 0.01, 8, mask=region)
    pts = np.asarray(corners, np.float64).reshape(-1, 2)
    given = pts.copy()
    out = call(where, "track()", flow.track, base, moved, pts)
    if not (isinstance(out, tuple) and len(out) == 2):
        fail(where, "track() must return (new_points, valid)")
    new, valid = np.asarray(out[0]), np.asarray(out[1])
    if new.shape != pts.shape:
        fail(where, f"track() returned points {new.shape} for input {pts.shape}")
    if valid.shape != (len(pts),) or valid.dtype != np.bool_:
        fail(
            where,
            f"track() returned valid {valid.shape} {valid.dtype}; expected ({len(pts)},) bool",
        )
    if not np.array_equal(pts, given):
        fail(where, "track() modified its input points")
    if valid.sum() < 0.5 * len(pts):
        fail(where, f"track() kept only {int(valid.sum())} of {len(pts)} points on a pure shift")
    err = np.hypot(*(new[valid] - pts[valid] - np.array(SHIFT)).T)
    if not np.isfinite(err).all() or float(np.median(err)) > SHIFT_TOLERANCE_PX:
        fail(
            where,
            f"track() recovered a {SHIFT} px shift with median error {float(np.median(err)):.3f}"
            f" px; at most {SHIFT_TOLERANCE_PX} expected",
        )
    empty = call(where, "track() of no points", flow.track, base, moved, np.zeros((0, 2)))
    if np.asarray(empty[0]).shape != (0, 2) or np.asarray(empty[1]).shape != (0,):
        fail(where, "track() with no points must return shapes (0, 2) and (0,)")


def zoom_flow(camera: CameraModel, tau: float = TAU_TRUE_S) -> Flow:
    """The flow of a pure approach with time-to-transit ``tau`` everywhere."""
    xs, ys = np.meshgrid(np.linspace(20, camera.width - 20, 12), np.linspace(20, 200, 9))
    pts = np.stack([xs.ravel(), ys.ravel()], axis=1)
    r = pts - np.array([camera.cx, camera.cy])
    pts = pts[np.hypot(r[:, 0], r[:, 1]) > 15]
    vel = (pts - np.array([camera.cx, camera.cy])) / tau
    dt = 1 / 30
    n = len(pts)
    return Flow(np.arange(n, dtype=np.int64), pts - vel * dt, pts, vel, np.ones(n, bool), dt)


def zoom_frame(camera: CameraModel, tau: float = TAU_TRUE_S) -> Frame:
    """A frame whose truth matches :func:`zoom_flow`: depth tau * v at 1 m/s."""
    truth = Truth(v_forward=1.0, depth=np.full((camera.height, camera.width), tau * 1.0))
    return Frame(0, 1.0, texture(), camera, omega=np.zeros(3), truth=truth)


def check_tau(cls: type[Any], config: BaseModel | None = None) -> None:
    """Finite positive tau within 10 % of the truth on a synthetic zoom.

    A stage with ``observe(frame)`` (one that reads the frame, e.g. simulator truth)
    is shown a frame consistent with the zoom first and may report tau at its own
    points; a flow-based stage must keep the flow's ids and return nothing for no flow.
    """
    where = describe("tau", cls)
    est = build("tau", cls, config)
    camera = CameraModel.from_hfov(WIDTH, HEIGHT, math.radians(70))
    flow = zoom_flow(camera)
    observes = callable(getattr(est, "observe", None))

    def estimate(f: Flow, omega: Any) -> Any:
        if observes:
            call(where, "observe(frame)", est.observe, zoom_frame(camera))
        return call(where, "estimate()", est.estimate, f, camera, omega)

    for omega in (None, np.zeros(3)):
        field = estimate(flow, omega)
        if not isinstance(field, TauField):
            fail(where, f"estimate() returned {type(field).__name__}; expected TauField")
        if len(field) < 0.5 * len(flow):
            fail(where, f"estimate() kept {len(field)} of {len(flow)} features of a pure zoom")
        if not observes and not set(field.ids.tolist()) <= set(flow.ids.tolist()):
            fail(where, "estimate() returned ids that are not in the flow")
        if field.points.shape != (len(field), 2) or field.tau.shape != (len(field),):
            fail(where, "estimate() returned points/tau whose shapes do not match its ids")
        if not (np.isfinite(field.tau).all() and (field.tau > 0).all()):
            fail(where, "estimate() returned non-finite or non-positive tau")
        median = float(np.median(field.tau))
        if abs(median - TAU_TRUE_S) > 0.1 * TAU_TRUE_S:
            fail(where, f"estimate() median tau {median:.3f} s on a zoom with tau {TAU_TRUE_S} s")
    if not observes and len(estimate(Flow.empty(1 / 30), None)):
        fail(where, "estimate() of an empty flow must be empty")


def check_rois(cls: type[Any], config: BaseModel | None = None) -> None:
    """Unique names, non-empty rectangles inside the image, names independent of size."""
    where = describe("rois", cls)
    layout = build("rois", cls, config)
    names: list[str] | None = None
    for w, h in ((640, 480), (WIDTH, HEIGHT)):
        regions = call(where, f"regions({w}, {h})", layout.regions, w, h)
        if not regions or not all(isinstance(r, Roi) for r in regions):
            fail(where, f"regions({w}, {h}) must return a non-empty list of Roi")
        got = [r.name for r in regions]
        if len(set(got)) != len(got):
            fail(where, f"regions({w}, {h}) has duplicate names {got}")
        for r in regions:
            if not (0 <= r.x0 < r.x1 <= w and 0 <= r.y0 < r.y1 <= h):
                fail(where, f"ROI {r.name!r} ({r.x0}, {r.y0}, {r.x1}, {r.y1}) not inside {w}x{h}")
        if names is not None and got != names:
            fail(where, f"regions() names change with the image size: {names} vs {got}")
        names = got


def check_controller(cls: type[Any], config: BaseModel | None = None) -> None:
    """rois() is a set of names; command() is finite for readings and for all-None."""
    where = describe("controller", cls)
    ctrl = build("controller", cls, config)
    rois = call(where, "rois()", ctrl.rois)
    if not isinstance(rois, set | frozenset) or not all(isinstance(n, str) for n in rois):
        fail(where, f"rois() must return a set of ROI names, got {rois!r}")
    names = sorted(rois)
    cases: dict[str, dict[str, RoiReading]] = {
        "readings": {n: RoiReading(n, 1.0 + 0.25 * i, 20) for i, n in enumerate(names)},
        "all-None readings": {n: RoiReading(n, None, 0) for n in names},
    }
    for label, readings in cases.items():
        for phase in ("sense", "act"):
            state = ControlState(t=1.0, phase=phase)
            cmd = call(where, f"command() with {label}", ctrl.command, readings, state)
            if not isinstance(cmd, Command):
                fail(where, f"command() returned {type(cmd).__name__}; expected Command")
            if not (math.isfinite(cmd.v) and math.isfinite(cmd.u)):
                fail(where, f"command() with {label} ({phase}) gave v={cmd.v}, u={cmd.u}")
