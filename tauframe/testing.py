"""Conformance checks a plugin author runs on their own stage.

``check_stage("detector", MyDetector)`` (or ``check_detector`` etc.) builds the stage
the way a pipeline does, from its ``Config`` defaults plus the ``type:`` tag the
core adds, and exercises it on synthetic images with known answers: what the
tracker, the tau field and the supervisor silently rely on (a platform: a short run,
driven as the pipeline drives it). A failure is an
``AssertionError`` naming the stage and the broken promise, so it reads well in
pytest and in a plain script. tauframe's own test suite runs every registered
stage through these checks.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

import cv2
import numpy as np
from pydantic import BaseModel, ValidationError

from tauframe.config.model import tagged_config
from tauframe.core.stages import KINDS, class_problem
from tauframe.core.synthetic import make_texture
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
from tauframe.extend.registry import StageInfo

__all__ = [
    "check_controller",
    "check_detector",
    "check_flow",
    "check_platform",
    "check_rois",
    "check_stage",
    "check_tau",
]

#: the size of the synthetic test images: small enough to keep the checks fast
WIDTH, HEIGHT = 320, 240
SHIFT = (1.6, -0.8)  # px, the known motion check_flow asks a flow stage to recover
SHIFT_TOLERANCE_PX = 0.2
TAU_TRUE_S = 2.0


def _fail(where: str, message: str) -> None:
    raise AssertionError(f"{where}: {message}")


def _call(where: str, label: str, fn: Callable[..., Any], *args: Any) -> Any:
    """Call a stage method; an exception becomes an AssertionError naming the call."""
    try:
        return fn(*args)
    except Exception as exc:
        _fail(where, f"{label} raised {type(exc).__name__}: {exc}")


def _where(kind: str, cls: type[Any]) -> str:
    return f"{kind} {getattr(cls, '__name__', cls)!r} (name {getattr(cls, 'name', '?')!r})"


def check_class(kind: str, cls: type[Any]) -> None:
    """The class-level contract the registry and config loader rely on (the same
    rule the registry applies at registration: :func:`tauframe.core.stages.class_problem`)."""
    if kind not in KINDS:
        raise ValueError(f"unknown stage kind {kind!r} (kinds: {', '.join(KINDS)})")
    problem = class_problem(kind, cls)
    if problem is not None:
        _fail(_where(kind, cls), problem)


def default_config(kind: str, cls: type[Any]) -> BaseModel:
    """What a pipeline passes for ``{type: <name>}``: the Config defaults plus the
    ``type:`` tag. A stage whose Config has required fields (say, explicit ROI
    rectangles) may give the smallest valid one as a class attribute
    ``example_config`` (a mapping); the checks then use that."""
    where = _where(kind, cls)
    info = StageInfo(kind, cls.name, cls, "conformance", "-", "-")
    example = dict(getattr(cls, "example_config", None) or {})
    try:
        cls.Config.model_validate(example)
        return tagged_config(info).model_validate({**example, "type": cls.name})
    except ValidationError as exc:
        first = exc.errors()[0]
        loc = ".".join(str(p) for p in first["loc"])
        hint = "fix example_config" if example else "pass config= or set example_config"
        _fail(where, f"Config() fails without arguments ({loc}: {first['msg']}); {hint}")
        raise  # unreachable: _fail raises


def needs_config(cls: type[Any]) -> list[str]:
    """Required Config fields not covered by an ``example_config``: such a stage cannot
    be checked without a config from its author."""
    example = getattr(cls, "example_config", None) or {}
    return [n for n, f in cls.Config.model_fields.items() if f.is_required() and n not in example]


def build(kind: str, cls: type[Any], config: BaseModel | None = None) -> Any:
    """Class checks, then ``cls(config)`` (default: :func:`default_config`)."""
    check_class(kind, cls)
    if config is None:
        config = default_config(kind, cls)
    try:
        return cls(config)
    except Exception as exc:
        _fail(_where(kind, cls), f"cls(config) raised {type(exc).__name__}: {exc}")


def _texture(seed: int = 7) -> Any:
    return make_texture(WIDTH, HEIGHT, seed)


def _check_points(where: str, call: str, pts: Any, max_points: int) -> Any:
    if not isinstance(pts, np.ndarray):
        _fail(where, f"{call} returned {type(pts).__name__}; expected a numpy array")
    if pts.ndim != 2 or pts.shape[1] != 2:
        _fail(where, f"{call} returned shape {pts.shape}; expected (N, 2)")
    if not np.issubdtype(pts.dtype, np.floating):
        _fail(where, f"{call} returned dtype {pts.dtype}; expected float")
    if not np.isfinite(pts).all():
        _fail(where, f"{call} returned non-finite points")
    x, y = pts[:, 0], pts[:, 1]
    if len(pts) and ((x < 0) | (x >= WIDTH) | (y < 0) | (y >= HEIGHT)).any():
        _fail(where, f"{call} returned points outside the {WIDTH}x{HEIGHT} image")
    if len(pts) > max_points:
        _fail(where, f"{call} returned {len(pts)} points; max_points was {max_points}")
    return pts


def check_detector(cls: type[Any], config: BaseModel | None = None) -> None:
    """Shape, dtype, bounds, max_points, mask (by nearest pixel), no input mutation."""
    where = _where("detector", cls)
    det = build("detector", cls, config)
    image = _texture()
    before = image.copy()
    got = _call(where, "detect(image, None, 200)", det.detect, image, None, 200)
    pts = _check_points(where, "detect(image, None, 200)", got, 200)
    if len(pts) == 0:
        _fail(where, "detect() found no point on a richly textured image")
    few = _call(where, "detect(image, None, 10)", det.detect, image, None, 10)
    _check_points(where, "detect(image, None, 10)", few, 10)
    mask = np.zeros((HEIGHT, WIDTH), np.uint8)
    mask[:, WIDTH // 2 :] = 255
    got = _call(where, "detect(image, mask, 200)", det.detect, image, mask, 200)
    half = _check_points(where, "detect(image, mask, 200)", got, 200)
    ix = np.rint(half[:, 0]).astype(int).clip(0, WIDTH - 1)
    iy = np.rint(half[:, 1]).astype(int).clip(0, HEIGHT - 1)
    bad = int((mask[iy, ix] == 0).sum())
    if bad:
        _fail(where, f"detect() put {bad} of {len(half)} points where the mask is 0")
    if len(half) == 0:
        _fail(where, "detect() found no point in the allowed half of the image")
    none = _call(where, "detect(zero mask)", det.detect, image, np.zeros_like(mask), 200)
    if len(_check_points(where, "detect(image, zero mask, 200)", none, 200)):
        _fail(where, f"detect() returned {len(none)} points under an all-zero mask")
    if not np.array_equal(image, before):
        _fail(where, "detect() modified its input image")


def shifted_pair(shift: tuple[float, float] = SHIFT) -> tuple[Any, Any]:
    """A texture and the same texture moved by ``shift`` px (bilinear resampling)."""
    base = _texture(11)
    m = np.array([[1.0, 0.0, shift[0]], [0.0, 1.0, shift[1]]])
    moved = cv2.warpAffine(base, m, (WIDTH, HEIGHT), flags=cv2.INTER_LINEAR)
    return base, moved


def check_flow(cls: type[Any], config: BaseModel | None = None) -> None:
    """Shapes, dtypes, empty input, no input mutation, and a pure shift recovered to
    within SHIFT_TOLERANCE_PX (median over the points it calls valid)."""
    where = _where("flow", cls)
    flow = build("flow", cls, config)
    base, moved = shifted_pair()
    margin = 24
    region = np.zeros_like(base)
    region[margin:-margin, margin:-margin] = 255
    corners = cv2.goodFeaturesToTrack(base, 100, 0.01, 8, mask=region)
    pts = np.asarray(corners, np.float64).reshape(-1, 2)
    given = pts.copy()
    out = _call(where, "track()", flow.track, base, moved, pts)
    if not (isinstance(out, tuple) and len(out) == 2):
        _fail(where, "track() must return (new_points, valid)")
    new, valid = np.asarray(out[0]), np.asarray(out[1])
    if new.shape != pts.shape:
        _fail(where, f"track() returned points {new.shape} for input {pts.shape}")
    if valid.shape != (len(pts),) or valid.dtype != np.bool_:
        _fail(
            where,
            f"track() returned valid {valid.shape} {valid.dtype}; expected ({len(pts)},) bool",
        )
    if not np.array_equal(pts, given):
        _fail(where, "track() modified its input points")
    if valid.sum() < 0.5 * len(pts):
        _fail(where, f"track() kept only {int(valid.sum())} of {len(pts)} points on a pure shift")
    err = np.hypot(*(new[valid] - pts[valid] - np.array(SHIFT)).T)
    if not np.isfinite(err).all() or float(np.median(err)) > SHIFT_TOLERANCE_PX:
        _fail(
            where,
            f"track() recovered a {SHIFT} px shift with median error {float(np.median(err)):.3f}"
            f" px; at most {SHIFT_TOLERANCE_PX} expected",
        )
    empty = _call(where, "track() of no points", flow.track, base, moved, np.zeros((0, 2)))
    if np.asarray(empty[0]).shape != (0, 2) or np.asarray(empty[1]).shape != (0,):
        _fail(where, "track() with no points must return shapes (0, 2) and (0,)")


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
    return Frame(0, 1.0, _texture(), camera, omega=np.zeros(3), truth=truth)


def check_tau(cls: type[Any], config: BaseModel | None = None) -> None:
    """Finite positive tau within 10 % of the truth on a synthetic zoom.

    A stage with ``observe(frame)`` (one that reads the frame, e.g. simulator truth)
    is shown a frame consistent with the zoom first and may report tau at its own
    points; a flow-based stage must keep the flow's ids and return nothing for no flow.
    """
    where = _where("tau", cls)
    est = build("tau", cls, config)
    camera = CameraModel.from_hfov(WIDTH, HEIGHT, math.radians(70))
    flow = zoom_flow(camera)
    observes = callable(getattr(est, "observe", None))

    def estimate(f: Flow, omega: Any) -> Any:
        if observes:
            _call(where, "observe(frame)", est.observe, zoom_frame(camera))
        return _call(where, "estimate()", est.estimate, f, camera, omega)

    for omega in (None, np.zeros(3)):
        field = estimate(flow, omega)
        if not isinstance(field, TauField):
            _fail(where, f"estimate() returned {type(field).__name__}; expected TauField")
        if len(field) < 0.5 * len(flow):
            _fail(where, f"estimate() kept {len(field)} of {len(flow)} features of a pure zoom")
        if not observes and not set(field.ids.tolist()) <= set(flow.ids.tolist()):
            _fail(where, "estimate() returned ids that are not in the flow")
        if field.points.shape != (len(field), 2) or field.tau.shape != (len(field),):
            _fail(where, "estimate() returned points/tau whose shapes do not match its ids")
        if not (np.isfinite(field.tau).all() and (field.tau > 0).all()):
            _fail(where, "estimate() returned non-finite or non-positive tau")
        median = float(np.median(field.tau))
        if abs(median - TAU_TRUE_S) > 0.1 * TAU_TRUE_S:
            _fail(where, f"estimate() median tau {median:.3f} s on a zoom with tau {TAU_TRUE_S} s")
    if not observes and len(estimate(Flow.empty(1 / 30), None)):
        _fail(where, "estimate() of an empty flow must be empty")


def check_rois(cls: type[Any], config: BaseModel | None = None) -> None:
    """Unique names, non-empty rectangles inside the image, names independent of size."""
    where = _where("rois", cls)
    layout = build("rois", cls, config)
    names: list[str] | None = None
    for w, h in ((640, 480), (WIDTH, HEIGHT)):
        regions = _call(where, f"regions({w}, {h})", layout.regions, w, h)
        if not regions or not all(isinstance(r, Roi) for r in regions):
            _fail(where, f"regions({w}, {h}) must return a non-empty list of Roi")
        got = [r.name for r in regions]
        if len(set(got)) != len(got):
            _fail(where, f"regions({w}, {h}) has duplicate names {got}")
        for r in regions:
            if not (0 <= r.x0 < r.x1 <= w and 0 <= r.y0 < r.y1 <= h):
                _fail(where, f"ROI {r.name!r} ({r.x0}, {r.y0}, {r.x1}, {r.y1}) not inside {w}x{h}")
        if names is not None and got != names:
            _fail(where, f"regions() names change with the image size: {names} vs {got}")
        names = got


def check_controller(cls: type[Any], config: BaseModel | None = None) -> None:
    """rois() is a set of names; command() is finite for readings and for all-None."""
    where = _where("controller", cls)
    ctrl = build("controller", cls, config)
    rois = _call(where, "rois()", ctrl.rois)
    if not isinstance(rois, set | frozenset) or not all(isinstance(n, str) for n in rois):
        _fail(where, f"rois() must return a set of ROI names, got {rois!r}")
    names = sorted(rois)
    cases: dict[str, dict[str, RoiReading]] = {
        "readings": {n: RoiReading(n, 1.0 + 0.25 * i, 20) for i, n in enumerate(names)},
        "all-None readings": {n: RoiReading(n, None, 0) for n in names},
    }
    for label, readings in cases.items():
        for phase in ("sense", "act"):
            state = ControlState(t=1.0, phase=phase)
            cmd = _call(where, f"command() with {label}", ctrl.command, readings, state)
            if not isinstance(cmd, Command):
                _fail(where, f"command() returned {type(cmd).__name__}; expected Command")
            if not (math.isfinite(cmd.v) and math.isfinite(cmd.u)):
                _fail(where, f"command() with {label} ({phase}) gave v={cmd.v}, u={cmd.u}")


class _Probe(Exception):
    """Raised inside a run to see that the platform's ``__exit__`` lets an error through."""


def _check_frame(where: str, n: int, frame: Any, last: Frame | None) -> None:
    """A Frame; a 2-D uint8 image of its camera's size and of the first frame's size;
    a finite time after the last frame's."""
    if not isinstance(frame, Frame):
        _fail(where, f"frames() yielded {type(frame).__name__}; expected Frame")
    image, cam = frame.image, frame.camera
    if not (isinstance(image, np.ndarray) and image.dtype == np.uint8 and image.ndim == 2):
        got = f"{getattr(image, 'dtype', type(image).__name__)} {np.shape(image)}"
        _fail(where, f"frame {n}: image is {got}; expected a 2-D uint8 (grey) array")
    size = f"{image.shape[1]}x{image.shape[0]}"
    if image.shape != (cam.height, cam.width):
        _fail(where, f"frame {n}: image is {size} but its camera says {cam.width}x{cam.height}")
    if last is not None and image.shape != last.image.shape:
        _fail(where, f"frame {n}: size {size} differs from the first frame's")
    if not math.isfinite(frame.t) or (last is not None and frame.t <= last.t):
        before = last.t if last is not None else None
        _fail(where, f"frame {n}: time {frame.t} does not follow the last one's {before}")


_END = object()


def _check_frames(where: str, platform: Any, frames: int) -> None:
    """Up to ``frames`` frames, each followed by ``apply``, as the pipeline does."""
    iterator = iter(_call(where, "frames()", platform.frames))
    last: Frame | None = None
    try:
        for n in range(frames):
            frame = _call(where, f"frames() at frame {n}", next, iterator, _END)
            if frame is _END:
                break
            _check_frame(where, n, frame, last)
            _call(where, "apply(Command(0.0, 0.0))", platform.apply, Command(0.0, 0.0))
            last = frame
    finally:
        close = getattr(iterator, "close", None)
        if callable(close):
            close()
    if last is None:
        _fail(where, "frames() yielded no frame")


def check_platform(cls: type[Any], config: BaseModel | None = None, frames: int = 3) -> None:
    """A short run, driven the way the pipeline drives a platform, then a failing one.

    The run: ``with platform:`` (``__enter__`` must give an object with ``frames``
    and ``apply``), ``frames`` frames, each followed by ``apply(Command(0.0, 0.0))``
    (a stop: safe on any robot), then ``__exit__``; ``facts()`` and ``metrics()``
    must then be mappings with string keys. Every frame must be a :class:`Frame`
    whose image is a 2-D uint8 array of its camera's size, one size for all frames,
    at finite, strictly increasing times. The failing run, on a fresh instance,
    raises inside the ``with`` after one frame: ``__exit__`` still runs and must let
    that error through (not raise another, not return True).

    It opens the platform, built from ``config`` or, as in every check, from the
    Config defaults (and ``example_config``): give a config that opens cheaply (a
    tiny recording, a short episode). A platform that needs a robot or hardware to
    open can be checked with :func:`check_class` alone.
    """
    where = _where("platform", cls)
    platform = build("platform", cls, config)
    with platform as entered:
        if not all(callable(getattr(entered, m, None)) for m in ("frames", "apply")):
            _fail(where, f"__enter__() returned {entered!r}; expected the platform")
        _check_frames(where, entered, frames)
    for method in ("facts", "metrics"):
        got = _call(where, f"{method}()", getattr(platform, method))
        if not (isinstance(got, Mapping) and all(isinstance(k, str) for k in got)):
            _fail(where, f"{method}() returned {got!r}; expected a mapping with str keys")
    second = build("platform", cls, config)
    try:
        with second as entered:
            _check_frames(where, entered, 1)
            raise _Probe
    except _Probe:
        pass
    except AssertionError:
        raise
    except Exception as exc:
        _fail(where, f"__exit__ raised {type(exc).__name__} after a failed run: {exc}")
    else:
        _fail(where, "__exit__ swallowed an error raised in the run; it must return None")


_CHECKS: dict[str, Callable[[type[Any], BaseModel | None], None]] = {
    "detector": check_detector,
    "flow": check_flow,
    "tau": check_tau,
    "rois": check_rois,
    "controller": check_controller,
    "platform": check_platform,
}


def check_stage(kind: str, cls: type[Any], config: BaseModel | None = None) -> None:
    """Run the checks of ``kind`` on ``cls``; raises AssertionError on the first failure."""
    if kind not in _CHECKS:
        raise ValueError(f"unknown stage kind {kind!r} (kinds: {', '.join(_CHECKS)})")
    _CHECKS[kind](cls, config)
