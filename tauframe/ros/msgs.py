"""ROS 2 message types as Cyclone DDS IDL structs, named the way rmw_cyclonedds names them.

ROS 2 maps ``pkg/msg/Type`` to the DDS type ``pkg::msg::dds_::Type_`` and
serialises it as plain XCDR1 (little-endian CDR): these dataclasses reproduce that,
field for field in the .msg order, so a ROS 2 node and this process read each
other's samples. ``uint8[]`` must be ``sequence[uint8]``: Python ``bytes`` encodes
identically but advertises ``sequence<octet>`` in the XTypes type information,
which a ROS 2 reader's ``sequence<uint8>`` does not match.

The stock serialiser packs a ``sequence[uint8]`` element by element (milliseconds
per VGA image) and deserialises it into a list of ints. Image and CompressedImage
therefore override :meth:`serialize` / :meth:`deserialize` for the common case
(little-endian XCDR1, no caller buffer): the fields before ``data`` still go through
the stock machinery, and ``data`` — always the last field — is one buffer copy.
``data`` may then be any buffer (bytes, memoryview, numpy uint8); received samples
hold a ``memoryview`` of the message. tests/test_ros_wire.py checks both paths
byte for byte against rosbags' independent CDR implementation.

Imports cyclonedds at module level: import this module only where DDS is used. No
``from __future__ import annotations``: cyclonedds resolves the annotations at run time.
"""

import struct
import sys
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import array, float64, int32, sequence, uint8, uint32

if TYPE_CHECKING:  # what the fields hold at run time; cyclonedds needs the IDL forms below
    Float64x9 = list[float]
    Float64x36 = list[float]
    Octets = Any
    Float64s = list[float]
    Strings = list[str]
else:
    Float64x9 = array[float64, 9]
    Float64x36 = array[float64, 36]
    Octets = sequence[uint8]
    Float64s = sequence[float64]
    Strings = sequence[str]

_LITTLE = sys.byteorder == "little"
#: False: the stock cyclonedds (de)serialiser for ``data``, for comparison and benchmarks
FAST_DATA = True


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32 = 0
    nanosec: uint32 = 0


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time = field(default_factory=Time)
    frame_id: str = ""


@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0
    w: float64 = 1.0


@dataclass
class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Point = field(default_factory=Point)
    orientation: Quaternion = field(default_factory=Quaternion)


@dataclass
class PoseWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::PoseWithCovariance_"):
    pose: Pose = field(default_factory=Pose)
    covariance: Float64x36 = field(default_factory=lambda: [0.0] * 36)


@dataclass
class Twist(IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
    linear: Vector3 = field(default_factory=Vector3)
    angular: Vector3 = field(default_factory=Vector3)


@dataclass
class TwistStamped(IdlStruct, typename="geometry_msgs::msg::dds_::TwistStamped_"):
    header: Header = field(default_factory=Header)
    twist: Twist = field(default_factory=Twist)


@dataclass
class TwistWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::TwistWithCovariance_"):
    twist: Twist = field(default_factory=Twist)
    covariance: Float64x36 = field(default_factory=lambda: [0.0] * 36)


@dataclass
class Odometry(IdlStruct, typename="nav_msgs::msg::dds_::Odometry_"):
    header: Header = field(default_factory=Header)
    child_frame_id: str = ""
    pose: PoseWithCovariance = field(default_factory=PoseWithCovariance)
    twist: TwistWithCovariance = field(default_factory=TwistWithCovariance)


@dataclass
class Imu(IdlStruct, typename="sensor_msgs::msg::dds_::Imu_"):
    header: Header = field(default_factory=Header)
    orientation: Quaternion = field(default_factory=Quaternion)
    orientation_covariance: Float64x9 = field(default_factory=lambda: [0.0] * 9)
    angular_velocity: Vector3 = field(default_factory=Vector3)
    angular_velocity_covariance: Float64x9 = field(default_factory=lambda: [0.0] * 9)
    linear_acceleration: Vector3 = field(default_factory=Vector3)
    linear_acceleration_covariance: Float64x9 = field(default_factory=lambda: [0.0] * 9)


class _Cdr:
    """Reads XCDR1 primitives; alignment counts from the end of the 4-byte header."""

    def __init__(self, data: bytes | memoryview) -> None:
        self.view = memoryview(data).cast("B")
        if len(self.view) < 4:
            raise ValueError(f"CDR message of {len(self.view)} bytes has no header")
        kind = self.view[1]
        if self.view[0] != 0 or kind not in (0, 1):
            raise ValueError(
                f"not a plain CDR message (encapsulation {bytes(self.view[:2]).hex()})"
            )
        self.order = "<" if kind == 1 else ">"
        self.pos = 4

    def _align(self, n: int) -> None:
        self.pos += (-(self.pos - 4)) % n

    def u32(self) -> int:
        self._align(4)
        (value,) = struct.unpack_from(self.order + "I", self.view, self.pos)
        self.pos += 4
        return int(value)

    def i32(self) -> int:
        self._align(4)
        (value,) = struct.unpack_from(self.order + "i", self.view, self.pos)
        self.pos += 4
        return int(value)

    def u8(self) -> int:
        value = self.view[self.pos]
        self.pos += 1
        return int(value)

    def string(self) -> str:
        n = self.u32()
        text = bytes(self.view[self.pos : self.pos + n - 1]).decode("utf-8")
        self.pos += n
        return text

    def octets(self) -> memoryview:
        n = self.u32()
        if self.pos + n > len(self.view):
            raise ValueError(f"CDR sequence of {n} bytes runs past the message end")
        out = self.view[self.pos : self.pos + n]
        self.pos += n
        return out

    def header(self) -> Header:
        sec = self.i32()
        nanosec = self.u32()
        return Header(Time(sec, nanosec), self.string())


def _view(data: Any) -> memoryview:
    if isinstance(data, list):
        return memoryview(bytes(data))
    return memoryview(data).cast("B")


def _serialize(msg: Any, buffer: Any, endianness: Any, use_version_2: Any) -> bytes:
    """Stock serialisation of everything but the trailing ``data``, then one copy of it."""
    view = _view(msg.data)
    little = (endianness is None and _LITTLE) or getattr(endianness, "name", "") == "Little"
    if not FAST_DATA or buffer is not None or use_version_2 or not little:
        stock = replace(msg, data=list(view))
        return bytes(IdlStruct.serialize(stock, buffer, endianness, use_version_2))
    head: bytes = IdlStruct.serialize(replace(msg, data=[]), None, endianness, None)
    return b"".join((head[:-4], struct.pack("<I", len(view)), view))


@dataclass
class Float64(IdlStruct, typename="std_msgs::msg::dds_::Float64_"):
    """A pan joint's position command (rad), as position controllers of
    ros2_control take it (``<controller>/commands`` carries Float64MultiArray; a
    single-joint forward command topic carries this)."""

    data: float64 = 0.0


@dataclass
class JointState(IdlStruct, typename="sensor_msgs::msg::dds_::JointState_"):
    """Joint names with their positions (rad), velocities (rad/s), efforts."""

    header: Header = field(default_factory=Header)
    name: Strings = field(default_factory=list)
    position: Float64s = field(default_factory=list)
    velocity: Float64s = field(default_factory=list)
    effort: Float64s = field(default_factory=list)


@dataclass
class Image(IdlStruct, typename="sensor_msgs::msg::dds_::Image_"):
    header: Header = field(default_factory=Header)
    height: uint32 = 0
    width: uint32 = 0
    encoding: str = ""
    is_bigendian: uint8 = 0
    step: uint32 = 0
    data: Octets = field(default_factory=list)

    def serialize(
        self, buffer: Any = None, endianness: Any = None, use_version_2: Any = None
    ) -> bytes:
        return _serialize(self, buffer, endianness, use_version_2)

    @classmethod
    def deserialize(cls, data: bytes, has_header: bool = True, use_version_2: Any = None) -> Any:
        if not FAST_DATA or not has_header or use_version_2 is not None:
            return super().deserialize(data, has_header=has_header, use_version_2=use_version_2)
        r = _Cdr(data)
        header = r.header()
        height, width = r.u32(), r.u32()
        encoding = r.string()
        is_bigendian = r.u8()
        step = r.u32()
        return cls(header, height, width, encoding, is_bigendian, step, r.octets())


@dataclass
class CompressedImage(IdlStruct, typename="sensor_msgs::msg::dds_::CompressedImage_"):
    header: Header = field(default_factory=Header)
    format: str = ""
    data: Octets = field(default_factory=list)

    def serialize(
        self, buffer: Any = None, endianness: Any = None, use_version_2: Any = None
    ) -> bytes:
        return _serialize(self, buffer, endianness, use_version_2)

    @classmethod
    def deserialize(cls, data: bytes, has_header: bool = True, use_version_2: Any = None) -> Any:
        if not FAST_DATA or not has_header or use_version_2 is not None:
            return super().deserialize(data, has_header=has_header, use_version_2=use_version_2)
        r = _Cdr(data)
        header = r.header()
        fmt = r.string()
        return cls(header, fmt, r.octets())


#: ROS 2 (Iron and later) type hashes, which rmw_cyclonedds advertises in each
#: endpoint's USER_DATA as ``typehash=<hash>;`` (for ``ros2 topic info -v``; matching
#: itself is by type name). tests/test_ros_wire.py recomputes them with rosbags.
TYPE_HASHES: dict[str, str] = {
    "sensor_msgs/msg/Image": (
        "RIHS01_d31d41a9a4c4bc8eae9be757b0beed306564f7526c88ea6a4588fb9582527d47"
    ),
    "sensor_msgs/msg/CompressedImage": (
        "RIHS01_15640771531571185e2efc8a100baf923961a4d15d5569652e6cb6691e8e371a"
    ),
    "sensor_msgs/msg/Imu": (
        "RIHS01_7d9a00ff131080897a5ec7e26e315954b8eae3353c3f995c55faf71574000b5b"
    ),
    "nav_msgs/msg/Odometry": (
        "RIHS01_3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0"
    ),
    "geometry_msgs/msg/Twist": (
        "RIHS01_9c45bf16fe0983d80e3cfe750d6835843d265a9a6c46bd2e609fcddde6fb8d2a"
    ),
    "geometry_msgs/msg/TwistStamped": (
        "RIHS01_5f0fcd4f81d5d06ad9b4c4c63e3ea51b82d6ae4d0558f1d475229b1121db6f64"
    ),
    "std_msgs/msg/Float64": (
        "RIHS01_705ba9c3d1a09df43737eb67095534de36fd426c0587779bda2bc51fe790182a"
    ),
    "sensor_msgs/msg/JointState": (
        "RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e"
    ),
}

#: ROS 2 type name -> IDL struct, for the types tauframe puts on the wire
TYPES: dict[str, type[IdlStruct]] = {
    "sensor_msgs/msg/Image": Image,
    "sensor_msgs/msg/CompressedImage": CompressedImage,
    "sensor_msgs/msg/Imu": Imu,
    "nav_msgs/msg/Odometry": Odometry,
    "geometry_msgs/msg/Twist": Twist,
    "geometry_msgs/msg/TwistStamped": TwistStamped,
    "std_msgs/msg/Float64": Float64,
    "sensor_msgs/msg/JointState": JointState,
}
