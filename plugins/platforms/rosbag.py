"""Replay of rosbag2 recordings (mcap or sqlite3) through ``rosbags``; no ROS needed.

A bag recorded on the robot replays open loop exactly like an image folder: the
camera topic (raw or compressed) gives the frames, an IMU or odometry topic the
angular velocity for derotation (averaged over each frame interval, rotated into
the camera frame), odometry the pose for the run log. rosbags is imported when a
bag is opened, so this module loads without the ``ros`` extra.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any, ClassVar, Literal

from pydantic import BaseModel, ConfigDict, Field

from tauframe.config.settings import Intrinsics
from tauframe.core.stages import OpenLoopPlatform
from tauframe.core.types import CameraModel, Command, Frame, Truth, camera_for, size_change
from tauframe.errors import DataError, UserError
from tauframe.extend.hookspecs import Register, hookimpl
from tauframe.io.datafiles import read_text
from tauframe.ros.convert import (
    OmegaWindow,
    camera_from_base,
    grey_of,
    imu_of,
    intrinsics_of,
    odom_of,
    raw_image_of,
    stamp_to_s,
)

IMAGE_TYPES = {"sensor_msgs/msg/Image": False, "sensor_msgs/msg/CompressedImage": True}
ODOMETRY = "nav_msgs/msg/Odometry"
IMU = "sensor_msgs/msg/Imu"
CAMERA_INFO = "sensor_msgs/msg/CameraInfo"


class RosbagConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    path: str = Field(description="rosbag2 directory (metadata.yaml), or one .mcap / .db3 file")
    image_topic: str | None = Field(None, description="default: the bag's only image topic")
    odometry_topic: str | None = Field(None, description="nav_msgs/Odometry: pose, yaw rate")
    imu_topic: str | None = Field(None, description="sensor_msgs/Imu: angular velocity")
    camera_info_topic: str | None = Field(None, description="sensor_msgs/CameraInfo: intrinsics")
    start: int = Field(0, ge=0, description="first image message (index on the image topic)")
    stop: int | None = Field(None, ge=1, description="image message index to stop before")
    stride: int = Field(1, ge=1)
    time: Literal["header", "bag"] = Field(
        "header", description="frame time: header stamps, or the bag's receive timestamps"
    )
    camera: Intrinsics | None = None
    hfov_deg: float = Field(60.0, gt=0, lt=180, description="without intrinsics or camera_info")
    omega_source: Literal["auto", "imu", "odometry", "none"] = "auto"
    camera_rpy_deg: tuple[float, float, float] = Field(
        (0.0, 0.0, 0.0), description="camera link mounting on base_link (URDF roll, pitch, yaw)"
    )


def _topics_line(connections: list[Any]) -> str:
    seen = {c.topic: c.msgtype for c in connections}
    return ", ".join(f"{t} [{m}]" for t, m in sorted(seen.items())) or "none"


def one_line(what: object, limit: int = 200) -> str:
    """An exception's (or any) text on one line, cut at ``limit``: rosbags passes on
    YAML's multi-line messages (the offending line and a caret), which must not
    become eight lines of a one-line error."""
    text = " ".join(str(what).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def check_metadata(path: Path) -> None:
    """A rosbag2 directory's metadata.yaml must be UTF-8 YAML holding a
    ``rosbag2_bagfile_information`` mapping; anything else is one DataError line
    naming the file (and the line), before rosbags reads it."""
    import yaml

    text = read_text(path, "rosbag2 metadata (YAML)")
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f":{mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or one_line(exc)
        raise DataError(f"{path}{where}: not valid YAML ({one_line(problem)})") from None
    info = data.get("rosbag2_bagfile_information") if isinstance(data, dict) else None
    if not isinstance(info, dict):
        raise DataError(
            f"{path}: expected rosbag2 metadata (a rosbag2_bagfile_information mapping),"
            f" got {one_line(repr(data), 60)}"
        )


class RosbagPlatform(OpenLoopPlatform):
    name: ClassVar[str] = "rosbag"
    Config: ClassVar[type[BaseModel]] = RosbagConfig

    def __init__(self, config: RosbagConfig) -> None:
        self.config = config
        self.path = Path(config.path).expanduser()
        if not self.path.exists():
            raise DataError(f"platform.path: {self.path}: no such file or directory")
        is_dir_bag = self.path.is_dir() and (self.path / "metadata.yaml").is_file()
        if not is_dir_bag and self.path.suffix not in (".mcap", ".db3"):
            raise DataError(
                f"platform.path: {self.path}: not a rosbag2 bag (expected a directory with"
                " metadata.yaml, or a .mcap or .db3 file)"
            )
        self.commands = 0
        self.R_cam_base = camera_from_base(config.camera_rpy_deg)
        with self._reader() as reader:
            conns = list(reader.connections)
            self.image_topic, self.compressed = self._image_topic(conns)
            self._check_topic(conns, "odometry_topic", {ODOMETRY})
            self._check_topic(conns, "imu_topic", {IMU})
            self._check_topic(conns, "camera_info_topic", {CAMERA_INFO})
            available = sum(c.msgcount for c in conns if c.topic == self.image_topic)
        if available == 0:
            raise DataError(f"{self.path}: topic {self.image_topic} has no messages")
        self.available = available
        self._indices = range(config.start, min(config.stop or available, available), config.stride)
        if not len(self._indices):
            raise DataError(
                f"{self.path}: topic {self.image_topic}: no message in start={config.start}"
                f" stop={config.stop} ({available} messages)"
            )
        self.total_frames: int | None = len(self._indices)
        source = config.omega_source
        if source == "auto":
            source = "imu" if config.imu_topic else "odometry" if config.odometry_topic else "none"
        self.omega_source = source

    @contextmanager
    def _reader(self) -> Iterator[Any]:
        """An open AnyReader; every failure to read the bag is one DataError line."""
        try:
            from rosbags.highlevel import AnyReader
            from rosbags.typesys import Stores, get_typestore
        except ImportError:
            raise UserError(
                "platform rosbag needs the rosbags package: pip install 'tauframe[ros]'"
            ) from None
        import sqlite3
        import struct

        from rosbags.highlevel import AnyReaderError
        from rosbags.rosbag2 import ReaderError

        if self.path.is_dir():
            check_metadata(self.path / "metadata.yaml")
        errors = (AnyReaderError, ReaderError, sqlite3.DatabaseError, struct.error, EOFError)
        try:
            with AnyReader([self.path], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as r:
                yield r
        except errors as exc:
            raise DataError(
                f"{self.path}: cannot read the bag, truncated or corrupt? ({one_line(exc)})"
            ) from None

    def _image_topic(self, conns: list[Any]) -> tuple[str, bool]:
        topic = self.config.image_topic
        if topic is None:
            images = sorted({c.topic for c in conns if c.msgtype in IMAGE_TYPES})
            if len(images) != 1:
                what = "no image topic" if not images else f"{len(images)} image topics"
                raise DataError(
                    f"platform.image_topic: {self.path} has {what}; name one"
                    f" (topics: {_topics_line(conns)})"
                )
            topic = images[0]
        self._check_topic(conns, "image_topic", set(IMAGE_TYPES), topic)
        msgtype = next(c.msgtype for c in conns if c.topic == topic)
        return topic, IMAGE_TYPES[msgtype]

    def _check_topic(
        self, conns: list[Any], field: str, types: set[str], topic: str | None = None
    ) -> None:
        topic = topic if topic is not None else getattr(self.config, field)
        if topic is None:
            return
        found = [c for c in conns if c.topic == topic]
        if not found:
            raise DataError(
                f"platform.{field}: topic {topic!r} is not in the bag {self.path}"
                f" (topics: {_topics_line(conns)})"
            )
        if found[0].msgtype not in types:
            raise DataError(
                f"platform.{field}: topic {topic} is {found[0].msgtype},"
                f" expected {' or '.join(sorted(types))}"
            )

    def frames(self) -> Iterator[Frame]:
        c = self.config
        wanted = {self.image_topic, c.odometry_topic, c.imu_topic, c.camera_info_topic} - {None}
        selected = set(self._indices)
        omega = OmegaWindow()
        odom = None
        intrinsics = c.camera
        k_source = "platform.camera"
        camera: CameraModel | None = None
        k = -1
        n = 0
        with self._reader() as reader:
            conns = [x for x in reader.connections if x.topic in wanted]
            for conn, log_ns, raw in reader.messages(connections=conns):
                if conn.topic != self.image_topic:
                    msg = reader.deserialize(raw, conn.msgtype)
                    if conn.topic == c.camera_info_topic and intrinsics is None:
                        k_source = f"{self.path}: {c.camera_info_topic}"
                        intrinsics = intrinsics_of(msg, k_source)
                    elif conn.topic == c.odometry_topic:
                        odom = odom_of(msg)
                        if self.omega_source == "odometry":
                            omega.add(odom.omega)
                    elif conn.topic == c.imu_topic and self.omega_source == "imu":
                        omega.add(imu_of(msg).omega)
                    continue
                k += 1
                if k not in selected:
                    continue
                msg = reader.deserialize(raw, conn.msgtype)
                try:
                    image = grey_of(raw_image_of(msg, self.compressed))
                except ValueError as exc:
                    raise DataError(f"{self.path}: {self.image_topic}: frame {k}: {exc}") from None
                if c.time == "header":
                    t = stamp_to_s(msg.header.stamp.sec, msg.header.stamp.nanosec)
                else:
                    t = log_ns * 1e-9
                h, w = image.shape[:2]
                problem = size_change(camera, w, h)
                if problem is not None:
                    raise DataError(f"{self.path}: {self.image_topic}: frame {k}: {problem}")
                camera = camera or camera_for(intrinsics, c.hfov_deg, w, h, k_source)
                w = omega.take() if self.omega_source != "none" else None
                truth = None if odom is None else Truth(odom.x, odom.y, odom.yaw, odom.v)
                yield Frame(n, t, image, camera, None if w is None else self.R_cam_base @ w, truth)
                n += 1
                if k >= self._indices[-1]:
                    return

    def apply(self, command: Command) -> None:
        self.commands += 1

    def facts(self) -> Mapping[str, Any]:
        return {
            **super().facts(),
            "path": str(self.path),
            "image_topic": self.image_topic,
            "compressed": self.compressed,
            "messages_available": self.available,
            "omega_source": self.omega_source,
        }

    def metrics(self) -> Mapping[str, Any]:
        return {"commands_logged": self.commands}


@hookimpl
def register_platforms(register: Register) -> None:
    register(RosbagPlatform)
