"""The dds backend's bytes are ROS 2's bytes.

rosbags is an independent implementation of ROS 2's CDR (it reads and writes bags
that ros2 bag produces), so "equal to rosbags' serialize_cdr" is the interoperability
check available without a ROS install: in memory for both (de)serialiser paths, and
for samples that really crossed the loopback interface to another process.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("cyclonedds")
pytest.importorskip("rosbags")

import cyclonedds.qos
from rosbags.typesys import Stores, get_typestore
from support.ros import LOOPBACK, ROOT, child_env, domain_id, loopback, unique_topic

from tauframe.ros import dds, msgs
from tauframe.ros.settings import QosSettings

TS = get_typestore(Stores.ROS2_JAZZY)
R = TS.types
RNG = np.random.default_rng(7)
IMAGE = RNG.integers(0, 256, (37, 53), dtype=np.uint8)  # odd sizes: no accidental alignment
JPEG = bytes(RNG.integers(0, 256, 1001, dtype=np.uint8))
COV36 = [float(i) * 0.5 for i in range(36)]
COV9 = [float(i) - 4.0 for i in range(9)]


def _dds_header(frame: str) -> msgs.Header:
    return msgs.Header(msgs.Time(-3, 999_999_999), frame)


def _ros_header(frame: str) -> Any:
    return R["std_msgs/msg/Header"](
        stamp=R["builtin_interfaces/msg/Time"](sec=-3, nanosec=999_999_999), frame_id=frame
    )


def _v(cls: str, x: float, y: float, z: float) -> Any:
    return R[cls](x=x, y=y, z=z)


def cases() -> dict[str, tuple[Any, Any]]:
    """ROS type -> (cyclonedds sample, the same message as a rosbags object)."""
    twist_d = msgs.Twist(msgs.Vector3(0.25, -1.0, 3.5), msgs.Vector3(0.0, 1e-3, -0.75))
    twist_r = R["geometry_msgs/msg/Twist"](
        linear=_v("geometry_msgs/msg/Vector3", 0.25, -1.0, 3.5),
        angular=_v("geometry_msgs/msg/Vector3", 0.0, 1e-3, -0.75),
    )
    quat_d = msgs.Quaternion(0.1, -0.2, 0.3, 0.9)
    quat_r = R["geometry_msgs/msg/Quaternion"](x=0.1, y=-0.2, z=0.3, w=0.9)
    odom_d = msgs.Odometry(
        _dds_header("odom"),
        "base_link_x",
        msgs.PoseWithCovariance(msgs.Pose(msgs.Point(1.5, -2.0, 0.0), quat_d), COV36),
        msgs.TwistWithCovariance(twist_d, COV36[::-1]),
    )
    odom_r = R["nav_msgs/msg/Odometry"](
        header=_ros_header("odom"),
        child_frame_id="base_link_x",
        pose=R["geometry_msgs/msg/PoseWithCovariance"](
            pose=R["geometry_msgs/msg/Pose"](
                position=_v("geometry_msgs/msg/Point", 1.5, -2.0, 0.0), orientation=quat_r
            ),
            covariance=np.array(COV36),
        ),
        twist=R["geometry_msgs/msg/TwistWithCovariance"](
            twist=twist_r, covariance=np.array(COV36[::-1])
        ),
    )
    imu_d = msgs.Imu(
        _dds_header("imu_link"),
        quat_d,
        COV9,
        msgs.Vector3(0.01, -0.02, 0.5),
        COV9,
        msgs.Vector3(0.0, 0.1, 9.81),
        COV9,
    )
    imu_r = R["sensor_msgs/msg/Imu"](
        header=_ros_header("imu_link"),
        orientation=quat_r,
        orientation_covariance=np.array(COV9),
        angular_velocity=_v("geometry_msgs/msg/Vector3", 0.01, -0.02, 0.5),
        angular_velocity_covariance=np.array(COV9),
        linear_acceleration=_v("geometry_msgs/msg/Vector3", 0.0, 0.1, 9.81),
        linear_acceleration_covariance=np.array(COV9),
    )
    h, w = IMAGE.shape
    return {
        "sensor_msgs/msg/Image": (
            msgs.Image(_dds_header("cam"), h, w, "mono8", 0, w, IMAGE),
            R["sensor_msgs/msg/Image"](
                header=_ros_header("cam"),
                height=h,
                width=w,
                encoding="mono8",
                is_bigendian=0,
                step=w,
                data=IMAGE.reshape(-1),
            ),
        ),
        "sensor_msgs/msg/CompressedImage": (
            msgs.CompressedImage(_dds_header("cam"), "jpeg", JPEG),
            R["sensor_msgs/msg/CompressedImage"](
                header=_ros_header("cam"),
                format="jpeg",
                data=np.frombuffer(JPEG, np.uint8),
            ),
        ),
        "geometry_msgs/msg/Twist": (twist_d, twist_r),
        "geometry_msgs/msg/TwistStamped": (
            msgs.TwistStamped(_dds_header("base_link"), twist_d),
            R["geometry_msgs/msg/TwistStamped"](header=_ros_header("base_link"), twist=twist_r),
        ),
        "nav_msgs/msg/Odometry": (odom_d, odom_r),
        "sensor_msgs/msg/Imu": (imu_d, imu_r),
        "std_msgs/msg/Float64": (msgs.Float64(-0.375), R["std_msgs/msg/Float64"](data=-0.375)),
        "sensor_msgs/msg/JointState": (
            msgs.JointState(_dds_header("base_link"), ["pan", "tilt"], [0.5, -0.25], [1.5], []),
            R["sensor_msgs/msg/JointState"](
                header=_ros_header("base_link"),
                name=["pan", "tilt"],
                position=np.array([0.5, -0.25]),
                velocity=np.array([1.5]),
                effort=np.array([], dtype=np.float64),
            ),
        ),
    }


CASES = cases()


def reference(typename: str) -> bytes:
    return bytes(TS.serialize_cdr(CASES[typename][1], typename))


@pytest.mark.parametrize("fast", [True, False], ids=["fast", "stock"])
@pytest.mark.parametrize("typename", sorted(CASES))
def test_wire_serialize_equals_rosbags(typename: str, fast: bool, monkeypatch: Any) -> None:
    monkeypatch.setattr(msgs, "FAST_DATA", fast)
    assert CASES[typename][0].serialize() == reference(typename)


def test_wire_type_names_follow_rmw_cyclonedds() -> None:
    for typename, cls in msgs.TYPES.items():
        pkg, _, name = typename.split("/")
        assert cls.__idl_typename__ == f"{pkg}::msg::dds_::{name}_"  # type: ignore[attr-defined]
    assert dds.dds_topic("/cmd_vel") == "rt/cmd_vel"
    assert dds.dds_topic("/jackal_velocity_controller/cmd_vel") == (
        "rt/jackal_velocity_controller/cmd_vel"
    )


@pytest.mark.parametrize("typename", ["sensor_msgs/msg/Image", "sensor_msgs/msg/CompressedImage"])
def test_wire_fast_deserialize_equals_stock(typename: str, monkeypatch: Any) -> None:
    """Both paths read rosbags' bytes, with the up-to-3 padding bytes DDS appends."""
    cls = type(CASES[typename][0])
    data = reference(typename)
    data += b"\0" * (-len(data) % 4)
    fast = cls.deserialize(data)
    monkeypatch.setattr(msgs, "FAST_DATA", False)
    stock = cls.deserialize(data)
    assert isinstance(stock.data, list) and isinstance(fast.data, memoryview)
    assert bytes(fast.data) == bytes(stock.data) == bytes(np.asarray(CASES[typename][1].data))
    assert fast.header == stock.header == msgs.Header(msgs.Time(-3, 999_999_999), "cam")
    if typename.endswith("/Image"):
        assert (fast.height, fast.width, fast.step, fast.encoding) == (37, 53, 53, "mono8")


def test_wire_fast_deserialize_rejects_truncated_message() -> None:
    data = reference("sensor_msgs/msg/Image")
    with pytest.raises(ValueError, match="runs past the message end"):
        msgs.Image.deserialize(data[:-10])


def test_wire_domain_xml_keeps_traffic_on_loopback() -> None:
    xml = dds.domain_xml(loopback())
    assert xml is not None
    assert '<NetworkInterface name="lo"/>' in xml
    assert "<AllowMulticast>false</AllowMulticast>" in xml
    assert '<Peer address="127.0.0.1"/>' in xml
    assert dds.domain_xml(type(loopback())()) is None


CHILD = r"""
import json, sys, time
from pathlib import Path
from tauframe.ros import dds, msgs
from tauframe.ros.settings import DdsSettings, QosSettings
spec = json.loads(sys.argv[1])
class Raw:
    def __init__(self, data):
        self.data = bytes(data)
session = dds.Session(spec["domain"], DdsSettings.model_validate(spec["dds"]))
readers = {}
for typename, topic in spec["topics"].items():
    cls = msgs.TYPES[typename]
    cls.deserialize = classmethod(lambda c, data, has_header=True, use_version_2=None: Raw(data))
    readers[typename] = session.reader(topic, cls, QosSettings(reliability="reliable", depth=4))
out = Path(spec["out"])
got = {}
deadline = time.monotonic() + 20
while len(got) < len(readers) and time.monotonic() < deadline:
    for typename, reader in readers.items():
        for sample in reader.take():
            got.setdefault(typename, sample.data.hex())
    time.sleep(0.01)
out.write_text(json.dumps(got))
"""


def test_wire_loopback_bytes_equal_rosbags(tmp_path: Path) -> None:
    """Samples written by this process and received by another over lo."""
    topics = {t: unique_topic(t.split("/")[-1].lower()) for t in CASES}
    domain = domain_id(1)
    spec = {"domain": domain, "dds": LOOPBACK, "topics": topics, "out": str(tmp_path / "got.json")}
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD, json.dumps(spec)], cwd=ROOT, env=child_env()
    )
    try:
        session = dds.Session(domain, loopback())
        reliable = QosSettings(reliability="reliable", depth=4)
        writers = {t: session.writer(topics[t], msgs.TYPES[t], reliable) for t in CASES}
        for typename, writer in writers.items():
            assert dds.wait_matched(writer.get_matched_subscriptions, 15), typename
            writer.write(CASES[typename][0])
        start = time.monotonic()
        assert child.wait(timeout=25) == 0
        elapsed = time.monotonic() - start
    finally:
        if child.poll() is None:
            child.kill()
        session.close()
    got = json.loads((tmp_path / "got.json").read_text())
    assert sorted(got) == sorted(CASES), f"received {sorted(got)} in {elapsed:.1f} s"
    for typename in CASES:
        raw, ref = bytes.fromhex(got[typename]), reference(typename)
        # DDS pads a sample to a multiple of 4 bytes; the CDR content is rosbags' exactly
        assert raw[: len(ref)] == ref, typename
        assert raw[len(ref) :] == b"\0" * (-len(ref) % 4), typename


def test_wire_endpoints_advertise_ros_type_hashes() -> None:
    assert {t: TS.hash_rihs01(t) for t in msgs.TYPES} == msgs.TYPE_HASHES
    session = dds.Session(domain_id(), loopback())
    try:
        topic = unique_topic("cmd_vel")
        reliable = QosSettings(reliability="reliable", depth=1)
        writer = session.writer(topic, msgs.Twist, reliable)
        reader = session.reader(topic, msgs.Twist, reliable)
        assert dds.wait_matched(reader.matched, 5)
        (handle,) = reader.reader.get_matched_publications()
        endpoint = reader.reader.get_matched_publication_data(handle)
        assert endpoint.type_name == "geometry_msgs::msg::dds_::Twist_"
        assert endpoint.topic_name == "rt" + topic
        userdata = endpoint.qos[cyclonedds.qos.Policy.Userdata].data
        assert userdata == f"typehash={msgs.TYPE_HASHES['geometry_msgs/msg/Twist']};".encode()
        del writer
    finally:
        session.close()
