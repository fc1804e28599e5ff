"""Data passed between stages.

All are frozen dataclasses holding numpy arrays so a stage cannot mutate what an
upstream stage or the run log still holds. Arrays are float64 unless noted; image
coordinates are pixels with x to the right and y down; time is in seconds of the
platform clock (never wall time, never an assumed frame rate).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from tauframe.errors import DataError

if TYPE_CHECKING:
    from tauframe.config.settings import Intrinsics

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]
Image = NDArray[np.uint8]


@dataclass(frozen=True)
class CameraModel:
    """Pinhole intrinsics of the (undistorted) camera."""

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int

    def __post_init__(self) -> None:
        # the last net: a camera is never built from impossible intrinsics, whichever
        # reader made it (the readers name their file or field first, see camera_for)
        problem = intrinsics_problem(self.fx, self.fy, self.cx, self.cy, self.width, self.height)
        if problem is not None:
            raise DataError(f"camera intrinsics: {problem}")

    @classmethod
    def from_hfov(cls, width: int, height: int, hfov_rad: float) -> CameraModel:
        """Square pixels and principal point at the image centre, as simulators render."""
        f = (width / 2.0) / math.tan(hfov_rad / 2.0)
        return cls(f, f, width / 2.0, height / 2.0, width, height)


def intrinsics_problem(
    fx: float, fy: float, cx: float, cy: float, width: float, height: float
) -> str | None:
    """What is impossible about these pinhole intrinsics for a ``width`` x ``height``
    image (infinite: the size is not known yet, so only cx, cy >= 0), or None. A
    negative focal length flips every tau's sign and scale (fx = -718 read tau
    0.27 s for a true 24 s), a zero or NaN one blinds every frame: so fx, fy finite
    and > 0, and the principal point finite and inside the image."""
    values = {"fx": fx, "fy": fy, "cx": cx, "cy": cy}
    for name, value in values.items():
        if not math.isfinite(value):
            return f"{name} = {value}: intrinsics must be finite numbers"
    for name in ("fx", "fy"):
        if values[name] <= 0:
            return f"{name} = {values[name]:g}: focal lengths must be > 0 (pixels)"
    if not (0 <= cx <= width and 0 <= cy <= height):
        if not math.isfinite(width + height):
            return f"principal point ({cx:g}, {cy:g}): expected cx, cy >= 0 (pixels)"
        return (
            f"principal point ({cx:g}, {cy:g}) is outside the {width:g}x{height:g} image;"
            " expected 0 <= cx <= width, 0 <= cy <= height (pixels)"
        )
    return None


def checked_camera(
    fx: float, fy: float, cx: float, cy: float, width: int, height: int, source: str
) -> CameraModel:
    """The camera, or a one-line DataError naming ``source`` (a file, a field, a
    topic) and what was expected."""
    problem = intrinsics_problem(fx, fy, cx, cy, width, height)
    if problem is not None:
        raise DataError(f"{source}: {problem}")
    return CameraModel(float(fx), float(fy), float(cx), float(cy), width, height)


def camera_for(
    intrinsics: Intrinsics | None,
    hfov_deg: float,
    width: int,
    height: int,
    source: str = "platform.camera",
) -> CameraModel:
    """A platform's camera at the size of its first frame: the configured (or
    recorded) intrinsics if there are any, else square pixels from the horizontal
    field of view. Replay, rosbag and the robot platform share this rule, and so
    the checks of :func:`intrinsics_problem` (``source`` names where the intrinsics
    came from: ``platform.camera``, a calib.txt, a camera_info topic)."""
    if intrinsics is not None:
        k = intrinsics
        return checked_camera(k.fx, k.fy, k.cx, k.cy, width, height, source)
    if not (math.isfinite(hfov_deg) and 0 < hfov_deg < 180):
        raise DataError(f"platform.hfov_deg: {hfov_deg}: expected a field of view in (0, 180)")
    return CameraModel.from_hfov(width, height, math.radians(hfov_deg))


def size_change(first: CameraModel | None, width: int, height: int) -> str | None:
    """The problem with a frame of ``width`` x ``height`` after a first frame of
    another size (the tracker and the ROIs assume one size), or None."""
    if first is None or (width, height) == (first.width, first.height):
        return None
    return f"size {width}x{height} differs from the first frame's {first.width}x{first.height}"


@dataclass(frozen=True)
class Truth:
    """Ground truth a platform may know about a frame; every field is optional.

    ``x, y, yaw`` is the robot (or camera) pose in the world plane; ``v_forward`` is
    the speed along the optical axis in m/s, which together with ``depth`` (metric
    Z along the optical axis, HxW) gives each pixel's true time-to-transit Z / v.
    """

    x: float | None = None
    y: float | None = None
    yaw: float | None = None
    v_forward: float | None = None
    depth: FloatArray | None = None
    T_world_cam: FloatArray | None = None


@dataclass(frozen=True)
class Motion:
    """What the robot's own sensors say about its rotation, for control.

    ``yaw_rate`` (rad/s, counter-clockwise seen from above, i.e. left) is a gyro's or
    the wheel odometry's measured turn rate over the interval that ended at this
    frame; ``heading`` (rad, any fixed origin) an odometry yaw. Either may be None.
    Unlike ``Truth`` this is what a real robot measures, so the supervisor may steer
    by it: it closes committed turns and lag-aware act phases on the measured
    heading change (docs/control.md). Never ground truth pose.
    """

    yaw_rate: float | None = None
    heading: float | None = None
    #: the camera's pan joint as its encoder reports it (rad, and rad/s over the
    #: interval that ended here; left positive), None without a pan joint
    pan: float | None = None
    pan_rate: float | None = None


@dataclass(frozen=True)
class CameraAim:
    """The gaze's command to a camera pan joint for the next frame interval.

    ``rate`` (rad/s, left positive, relative to the body) is the feed-forward;
    ``angle`` (rad) the joint angle to be at by the next frame, for a joint with a
    position loop (a pan-tilt unit takes it as its position command), or None.
    """

    rate: float
    angle: float | None = None


@dataclass(frozen=True)
class Frame:
    """One camera image with its time and what is known about it.

    ``omega`` is the camera's angular velocity in rad/s in camera coordinates
    (x right, y down, z forward), from odometry, an IMU or simulator truth; it is
    what derotation needs and is ``None`` where the platform cannot provide it.
    ``motion`` is the robot's measured rotation for control (``Motion``); ``truth``
    is for evaluation only and never reaches the supervisor. ``velocity`` is the
    camera's translational velocity in m/s in camera coordinates (odometry, visual
    odometry, a replay's poses), whose image is the focus of expansion
    (``foe.source: velocity``); ``None`` where it is not known.
    """

    index: int
    t: float
    image: Image
    camera: CameraModel
    omega: FloatArray | None = None
    truth: Truth | None = None
    motion: Motion | None = None
    velocity: FloatArray | None = None


@dataclass(frozen=True)
class Tracks:
    """Live feature tracks after a frame: ids are unique over a run, ages in frames."""

    ids: IntArray
    points: FloatArray  # (N, 2)
    ages: IntArray

    def __len__(self) -> int:
        return int(self.ids.shape[0])


@dataclass(frozen=True)
class Flow:
    """Sparse flow of the tracks that survived from the previous frame to this one.

    ``points0`` are positions in the previous frame, ``points`` in this one,
    ``velocities`` (points - points0) / dt in px/s with dt from the timestamps.
    """

    ids: IntArray
    points0: FloatArray
    points: FloatArray
    velocities: FloatArray
    valid: BoolArray
    dt: float

    @classmethod
    def empty(cls, dt: float = 0.0) -> Flow:
        z = np.zeros((0, 2))
        return cls(np.zeros(0, np.int64), z, z.copy(), z.copy(), np.zeros(0, bool), dt)

    def __len__(self) -> int:
        return int(self.ids.shape[0])


@dataclass(frozen=True)
class TauField:
    """Per-feature time-to-transit in seconds; ``n_dropped`` counts the features the
    estimator dropped for any reason, ``n_rejected`` how many of those it dropped as
    inconsistent with the ego-motion (``reject_deg``), so n_rejected <= n_dropped.

    ``r`` and ``flow`` (optional; None from an estimator that does not give them) are
    the kept features' position about the tau centre (px) and their (derotated) flow
    (px/s): what a region-level ROI estimator (``rois.estimator: divergence``, a
    weighted statistic) needs beyond the per-feature tau.
    """

    ids: IntArray
    points: FloatArray
    tau: FloatArray
    n_dropped: int = 0
    n_rejected: int = 0
    r: FloatArray | None = None
    flow: FloatArray | None = None

    def __len__(self) -> int:
        return int(self.ids.shape[0])

    def subset(self, keep: BoolArray, tau: FloatArray | None = None) -> TauField:
        """The features where ``keep`` (with ``tau`` replacing their tau if given), their
        r and flow with them; counts are not carried over."""
        r = None if self.r is None else self.r[keep]
        flow = None if self.flow is None else self.flow[keep]
        t = self.tau[keep] if tau is None else tau
        return TauField(self.ids[keep], self.points[keep], t, 0, 0, r, flow)


@dataclass(frozen=True)
class Roi:
    """A named pixel rectangle [x0, x1) x [y0, y1)."""

    name: str
    x0: float
    y0: float
    x1: float
    y1: float

    def contains(self, points: FloatArray) -> BoolArray:
        x, y = points[:, 0], points[:, 1]
        inside: BoolArray = (x >= self.x0) & (x < self.x1) & (y >= self.y0) & (y < self.y1)
        return inside


@dataclass(frozen=True)
class WallFit:
    """A region's features fitted as one vertical plane: 1/tau = a + b * xn.

    Why it holds: a ray at bearing beta meets the wall line p X + q Y = 1 (robot frame,
    X ahead, Y left) at X with 1/X = p + q tan(beta), and tau = X / v; with
    xn = (x - x_foe) / fx = -tan(beta) that is a = v p, b = -v q. So the fit gives,
    without knowing the speed, which side of the path the wall is on (its nearest
    point: left when b < 0) and where it vanishes (the bearing to turn to in order
    to run parallel to it), whichever ROI its features fall in: a robot yawed at a
    wall sees its far part across the image centre (:mod:`tauframe.core.wallfit`).
    """

    a: float  # 1/s
    b: float  # 1/s per unit of normalised image x (right positive)
    #: the median normalised x of the fitted features: where in the image the region
    #: saw the wall (nan when not known, e.g. an older log; not compared: nan != nan)
    x: float = field(default=math.nan, compare=False)

    @property
    def side(self) -> float:
        """+1 when the wall's nearest point is on the left, -1 on the right."""
        return 1.0 if self.b < 0.0 else -1.0

    @property
    def bearing(self) -> float:
        """The wall's vanishing direction, rad from the direction of travel, left
        positive: 0 for a wall parallel to the path, +-pi/2 for one straight ahead."""
        if self.b == 0.0:
            return math.copysign(math.pi / 2.0, self.a)
        return math.atan(self.a / self.b)

    def distance(self, speed: float) -> float:
        """The perpendicular distance to the wall's line, m, at ``speed`` m/s."""
        return speed / math.hypot(self.a, self.b)


@dataclass(frozen=True)
class RoiReading:
    """The robust tau of one region, or ``None`` when it had fewer than min_count features;
    ``wall`` the plane fitted to its features (None when they cannot fix one)."""

    name: str
    value: float | None
    count: int
    wall: WallFit | None = None


Readings = Mapping[str, RoiReading]


@dataclass(frozen=True)
class Command:
    """Forward speed v (m/s) and turn rate u (rad/s, positive = counter-clockwise = left)."""

    v: float
    u: float
    law: str = ""
    phase: str = ""

    @classmethod
    def stop(cls, law: str = "stop", phase: str = "") -> Command:
        return cls(0.0, 0.0, law, phase)


@dataclass(frozen=True)
class ControlState:
    """What a controller may know besides the readings: the time and the phase."""

    t: float
    phase: str = "act"
    extras: Mapping[str, float] = field(default_factory=dict)
