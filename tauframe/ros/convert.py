"""ROS 2 message fields to and from tauframe's types, independent of any middleware.

The DDS backend, the rclpy backend, the rosbag platform, the recorder and the sim
bridge all meet here: each turns its own message objects into the neutral samples
below, so image decoding, stamps and frame conventions are written (and tested) once.
Only numpy and OpenCV are needed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import cv2
import numpy as np

from tauframe.core.types import FloatArray, Image

if TYPE_CHECKING:
    from tauframe.config.settings import Intrinsics

#: sensor_msgs/Image encodings accepted, with their channel count
RAW_ENCODINGS: dict[str, int] = {
    "mono8": 1,
    "8UC1": 1,
    "rgb8": 3,
    "bgr8": 3,
    "rgba8": 4,
    "bgra8": 4,
}
#: sensor_msgs/CompressedImage formats accepted
COMPRESSED_FORMATS = ("jpeg", "png")

#: base_link (x forward, y left, z up; REP 103) -> camera optical frame (x right,
#: y down, z forward): the rows are the optical axes written in base coordinates
R_OPTICAL_LINK: FloatArray = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]])


@dataclass(frozen=True)
class RawImage:
    """One camera message, raw or compressed, as every source delivers it."""

    stamp_s: float
    frame_id: str
    data: Any  # any buffer: bytes, memoryview, array.array, numpy uint8
    compressed: bool
    encoding: str = ""  # raw: the encoding; compressed: the format string
    height: int = 0
    width: int = 0
    step: int = 0
    is_bigendian: int = 0


@dataclass(frozen=True)
class OdomSample:
    """nav_msgs/Odometry reduced to the plane: pose in the odom frame, body twist."""

    stamp_s: float
    x: float
    y: float
    yaw: float
    v: float
    omega: FloatArray  # body angular velocity (base frame), rad/s


@dataclass(frozen=True)
class ImuSample:
    stamp_s: float
    omega: FloatArray  # angular velocity in the IMU's (= base) frame, rad/s


@dataclass(frozen=True)
class JointSample:
    """One joint of a sensor_msgs/JointState: position (rad), velocity (rad/s) or None."""

    stamp_s: float
    position: float
    velocity: float | None


def stamp_to_s(sec: int, nanosec: int) -> float:
    return float(sec) + float(nanosec) * 1e-9


def s_to_stamp(t: float) -> tuple[int, int]:
    """builtin_interfaces/Time of a time in seconds; nanosec always in [0, 1e9)."""
    ns = round(t * 1e9)
    sec, nanosec = divmod(ns, 1_000_000_000)
    return int(sec), int(nanosec)


def yaw_from_quaternion(x: float, y: float, z: float, w: float) -> float:
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def quaternion_from_yaw(yaw: float) -> tuple[float, float, float, float]:
    return 0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0)


def camera_from_base(rpy_deg: Sequence[float]) -> FloatArray:
    """Rotation taking base-frame vectors to the camera optical frame.

    ``rpy_deg`` is the camera link's mounting as a URDF joint from base_link writes it
    (roll, pitch, yaw about the base axes), so a user copies it from their robot
    description. Zero is a forward camera on a z-up base, where a yaw rate wz becomes
    omega_cam = (0, -wz, 0).
    """
    r, p, y = (math.radians(a) for a in rpy_deg)
    cr, sr, cp, sp, cy, sy = (
        math.cos(r),
        math.sin(r),
        math.cos(p),
        math.sin(p),
        math.cos(y),
        math.sin(y),
    )
    r_base_link = np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )
    rot: FloatArray = R_OPTICAL_LINK @ r_base_link.T
    return rot


class OmegaWindow:
    """Mean body angular velocity since the last frame.

    Flow is measured between two frames, so derotation wants the rotation over that
    interval, not the last IMU sample; with no new sample it repeats the last mean.
    """

    def __init__(self) -> None:
        self._sum = np.zeros(3)
        self._n = 0
        self._last: FloatArray | None = None

    def add(self, omega: FloatArray) -> None:
        self._sum += omega
        self._n += 1

    def take(self) -> FloatArray | None:
        if self._n:
            self._last = self._sum / self._n
            self._sum = np.zeros(3)
            self._n = 0
        return None if self._last is None else self._last.copy()


def _buffer(data: Any) -> np.ndarray:
    if isinstance(data, np.ndarray):
        return data.reshape(-1).view(np.uint8)
    return np.frombuffer(memoryview(data).cast("B"), dtype=np.uint8)


def grey_from_raw(
    encoding: str, height: int, width: int, step: int, data: Any, is_bigendian: int = 0
) -> Image:
    """8-bit grey image of a sensor_msgs/Image; ValueError names what is wrong."""
    channels = RAW_ENCODINGS.get(encoding)
    if channels is None:
        raise ValueError(
            f"unsupported image encoding {encoding!r} (supported: {', '.join(RAW_ENCODINGS)})"
        )
    if height <= 0 or width <= 0:
        raise ValueError(f"image size {width}x{height} is empty")
    step = step or width * channels
    if step < width * channels:
        raise ValueError(f"step {step} is shorter than a {width}-pixel {encoding} row")
    buf = _buffer(data)
    if buf.size < step * height:
        raise ValueError(f"image data has {buf.size} bytes, expected step*height = {step * height}")
    rows = buf[: step * height].reshape(height, step)[:, : width * channels]
    if channels == 1:
        return np.ascontiguousarray(rows)
    pixels = rows.reshape(height, width, channels)
    code = {
        "rgb8": cv2.COLOR_RGB2GRAY,
        "bgr8": cv2.COLOR_BGR2GRAY,
        "rgba8": cv2.COLOR_RGBA2GRAY,
        "bgra8": cv2.COLOR_BGRA2GRAY,
    }[encoding]
    grey: Image = cv2.cvtColor(np.ascontiguousarray(pixels), code)
    return grey


def compressed_format(fmt: str) -> str:
    """'jpeg' or 'png' of a CompressedImage format, including image_transport's
    'rgb8; jpeg compressed bgr8' form; ValueError otherwise."""
    text = fmt.lower()
    for name, aliases in (("jpeg", ("jpeg", "jpg")), ("png", ("png",))):
        if any(a in text.replace(";", " ").split() for a in aliases):
            return name
    raise ValueError(
        f"unsupported compressed format {fmt!r} (supported: {', '.join(COMPRESSED_FORMATS)})"
    )


def grey_from_compressed(fmt: str, data: Any) -> Image:
    compressed_format(fmt)
    image = cv2.imdecode(_buffer(data), cv2.IMREAD_GRAYSCALE)
    if image is None:
        raise ValueError(f"cannot decode the {fmt!r} compressed image")
    grey: Image = image
    return grey


def grey_of(raw: RawImage) -> Image:
    if raw.compressed:
        return grey_from_compressed(raw.encoding, raw.data)
    return grey_from_raw(raw.encoding, raw.height, raw.width, raw.step, raw.data, raw.is_bigendian)


# --- messages of any library (cyclonedds IDL, rclpy, rosbags): same field names --------


def raw_image_of(msg: Any, compressed: bool) -> RawImage:
    """The neutral image of a sensor_msgs/Image or CompressedImage object."""
    stamp = stamp_to_s(msg.header.stamp.sec, msg.header.stamp.nanosec)
    if compressed:
        return RawImage(stamp, msg.header.frame_id, msg.data, True, msg.format)
    return RawImage(
        stamp,
        msg.header.frame_id,
        msg.data,
        False,
        msg.encoding,
        int(msg.height),
        int(msg.width),
        int(msg.step),
        int(msg.is_bigendian),
    )


def odom_of(msg: Any) -> OdomSample:
    p = msg.pose.pose
    q = p.orientation
    tw = msg.twist.twist
    return OdomSample(
        stamp_to_s(msg.header.stamp.sec, msg.header.stamp.nanosec),
        float(p.position.x),
        float(p.position.y),
        yaw_from_quaternion(q.x, q.y, q.z, q.w),
        float(tw.linear.x),
        np.array([tw.angular.x, tw.angular.y, tw.angular.z], dtype=np.float64),
    )


def joint_of(msg: Any, name: str) -> JointSample | None:
    """The joint ``name`` of a JointState, or None when the message does not carry it
    (a JointState may list any subset of a robot's joints, in any order)."""
    names = list(msg.name)
    if name not in names:
        return None
    i = names.index(name)
    position = list(msg.position)
    if i >= len(position) or not math.isfinite(float(position[i])):
        return None
    velocity = list(msg.velocity)
    rate = float(velocity[i]) if i < len(velocity) and math.isfinite(float(velocity[i])) else None
    return JointSample(
        stamp_to_s(msg.header.stamp.sec, msg.header.stamp.nanosec), float(position[i]), rate
    )


def imu_of(msg: Any) -> ImuSample:
    w = msg.angular_velocity
    return ImuSample(
        stamp_to_s(msg.header.stamp.sec, msg.header.stamp.nanosec),
        np.array([w.x, w.y, w.z], dtype=np.float64),
    )


def intrinsics_of(msg: Any, source: str) -> Intrinsics:
    """Pinhole intrinsics from a sensor_msgs/CameraInfo's K (row-major 3x3). A K
    that is not finite with fx, fy > 0 and cx, cy >= 0 (an all-zero K is what an
    uncalibrated driver publishes) is a one-line DataError naming ``source``; the
    principal point is checked against the image size at the first frame."""
    from tauframe.config.settings import Intrinsics
    from tauframe.core.types import intrinsics_problem
    from tauframe.errors import DataError

    try:
        k = [float(v) for v in msg.k]
    except (TypeError, ValueError):
        raise DataError(f"{source}: K: expected 9 numbers") from None
    if len(k) != 9:
        raise DataError(f"{source}: K: expected 9 numbers, got {len(k)}")
    fx, fy, cx, cy = k[0], k[4], k[2], k[5]
    problem = intrinsics_problem(fx, fy, cx, cy, math.inf, math.inf)
    if problem is not None:
        raise DataError(f"{source}: K: {problem}")
    return Intrinsics(fx=fx, fy=fy, cx=cx, cy=cy)
