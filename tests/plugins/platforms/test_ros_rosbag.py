"""The rosbag platform: bags written with rosbags replay like the same images on disk."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest

pytest.importorskip("rosbags")

from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from tauframe.config.model import validate
from tauframe.core.pipeline import FrameResult, Pipeline
from tauframe.core.synthetic import PlaneScene
from tauframe.errors import DataError
from tauframe.extend.registry import Registry
from tauframe.ros.convert import quaternion_from_yaw, s_to_stamp, stamp_to_s

TS = get_typestore(Stores.ROS2_JAZZY)
T = TS.types
STORAGES = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}
SCENE = PlaneScene(width=320, height=240, fps=20.0, z0=6.0, v=1.0, seed=4)
N = 8


@pytest.fixture(scope="module")
def images() -> list[np.ndarray]:
    return [f.image for f in SCENE.frames(N)]


def header(t: float, frame: str = "cam") -> Any:
    sec, ns = s_to_stamp(t)
    return T["std_msgs/msg/Header"](
        stamp=T["builtin_interfaces/msg/Time"](sec=sec, nanosec=ns), frame_id=frame
    )


def image_msg(t: float, img: np.ndarray, encoding: str = "mono8") -> Any:
    h, w = img.shape[:2]
    step = w * (img.shape[2] if img.ndim == 3 else 1)
    return T["sensor_msgs/msg/Image"](
        header=header(t), height=h, width=w, encoding=encoding, is_bigendian=0, step=step,
        data=np.ascontiguousarray(img).reshape(-1),
    )  # fmt: skip


def vec(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> Any:
    return T["geometry_msgs/msg/Vector3"](x=x, y=y, z=z)


def imu_msg(t: float, wz: float) -> Any:
    return T["sensor_msgs/msg/Imu"](
        header=header(t, "imu"),
        orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
        orientation_covariance=np.zeros(9),
        angular_velocity=vec(z=wz),
        angular_velocity_covariance=np.zeros(9),
        linear_acceleration=vec(z=9.81),
        linear_acceleration_covariance=np.zeros(9),
    )


def odom_msg(t: float, x: float, yaw: float, v: float) -> Any:
    qx, qy, qz, qw = quaternion_from_yaw(yaw)
    pose = T["geometry_msgs/msg/Pose"](
        position=T["geometry_msgs/msg/Point"](x=x, y=0.0, z=0.0),
        orientation=T["geometry_msgs/msg/Quaternion"](x=qx, y=qy, z=qz, w=qw),
    )
    twist = T["geometry_msgs/msg/Twist"](linear=vec(x=v), angular=vec())
    return T["nav_msgs/msg/Odometry"](
        header=header(t, "odom"),
        child_frame_id="base_link",
        pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=np.zeros(36)),
    )


def write_bag(
    path: Path,
    storage: str,
    frames: list[tuple[float, Any]],
    image_type: str = "sensor_msgs/msg/Image",
    extra: dict[str, tuple[str, list[tuple[float, Any]]]] | None = None,
) -> Path:
    """A rosbag2 bag; bag (log) time = header time + 5 ms, as a recorder would see."""
    with Writer(path, version=9, storage_plugin=STORAGES[storage]) as w:
        streams = {"/camera/image_raw": (image_type, frames), **(extra or {})}
        rows = []
        for topic, (msgtype, msgs) in streams.items():
            conn = w.add_connection(topic, msgtype, typestore=TS)
            rows += [(t, conn, msgtype, m) for t, m in msgs]
        for t, conn, msgtype, m in sorted(rows, key=lambda r: r[0]):
            w.write(conn, round((t + 0.005) * 1e9), TS.serialize_cdr(m, msgtype))
    return path


def stamps() -> list[float]:
    return [stamp_to_s(*s_to_stamp(100.0 + k / SCENE.fps)) for k in range(N)]


def raw_frames(images: list[np.ndarray]) -> list[tuple[float, Any]]:
    return [(t, image_msg(t, img)) for t, img in zip(stamps(), images, strict=True)]


def run(registry: Registry, platform: dict[str, Any]) -> list[FrameResult]:
    cam = SCENE.camera
    config = validate(
        {
            "platform": {
                **platform,
                "camera": {"fx": cam.fx, "fy": cam.fy, "cx": cam.cx, "cy": cam.cy},
            },
            "detector": {"type": "orb"},
            "rois": {"type": "paper5", "min_count": 3},
            "supervisor": {"redetect": {"max_features": 300, "min_tracks": 50}},
        },
        registry,
        "test",
    )
    out: list[FrameResult] = []
    Pipeline(config, registry).run(out.append)
    return out


@pytest.mark.parametrize("storage", sorted(STORAGES))
def test_rosbag_replay_equals_image_folder(
    storage: str, registry: Registry, images: list[np.ndarray], tmp_path: Path
) -> None:
    folder = tmp_path / "images"
    folder.mkdir()
    for k, img in enumerate(images):
        cv2.imwrite(str(folder / f"{k:04d}.png"), img)
    (tmp_path / "times.txt").write_text("".join(f"{t!r}\n" for t in stamps()))
    bag = write_bag(tmp_path / "bag", storage, raw_frames(images))
    a = run(
        registry, {"type": "replay", "path": str(folder), "timestamps": str(tmp_path / "times.txt")}
    )
    b = run(registry, {"type": "rosbag", "path": str(bag)})
    assert len(a) == len(b) == N
    assert sum(len(r.tau) for r in a) > 100  # enough features that equality means something
    for ra, rb in zip(a, b, strict=True):
        assert ra.frame.t == rb.frame.t
        assert np.array_equal(ra.frame.image, rb.frame.image)
        assert np.array_equal(ra.flow.ids, rb.flow.ids)
        assert np.array_equal(ra.flow.points, rb.flow.points)
        assert np.array_equal(ra.tau.tau, rb.tau.tau)
        assert {n: r.value for n, r in ra.readings.items()} == {
            n: r.value for n, r in rb.readings.items()
        }


def test_rosbag_compressed_imu_stride_and_header_time(
    images: list[np.ndarray], tmp_path: Path, registry: Registry
) -> None:
    frames = []
    for t, img in zip(stamps(), images, strict=True):
        _, png = cv2.imencode(".png", img)
        frames.append(
            (
                t,
                T["sensor_msgs/msg/CompressedImage"](
                    header=header(t), format="png", data=png.reshape(-1)
                ),
            )
        )
    imu_times = [99.995 + 0.01 * k for k in range(41)]  # never tied with a frame
    imu = [(t, imu_msg(t, 0.1 * k)) for k, t in enumerate(imu_times)]
    odom = [(t - 0.001, odom_msg(t, float(k), 0.1 * k, 1.0)) for k, t in enumerate(stamps())]
    bag = write_bag(
        tmp_path / "bag", "mcap", frames, "sensor_msgs/msg/CompressedImage",
        {"/imu": ("sensor_msgs/msg/Imu", imu), "/odom": ("nav_msgs/msg/Odometry", odom)},
    )  # fmt: skip
    from tauframe.plugins.platforms.rosbag import RosbagConfig, RosbagPlatform

    cfg = RosbagConfig(path=str(bag), imu_topic="/imu", odometry_topic="/odom", start=1, stride=3)
    p = RosbagPlatform(cfg)
    got = list(p.frames())
    assert p.total_frames == len(got) == 3  # image messages 1, 4, 7
    assert [f.t for f in got] == [stamps()[k] for k in (1, 4, 7)]
    assert np.array_equal(got[0].image, images[1])
    # IMU z rates 0.1 k at 10 ms steps; a frame averages the samples since the previous
    # one (bag order: log time, which is header time + 5 ms for every message here)
    for f, (lo, hi) in zip(got[1:], [(1, 4), (4, 7)], strict=True):
        ks = [k for k, t in enumerate(imu_times) if stamps()[lo] < t <= stamps()[hi]]
        assert f.omega is not None and len(ks) >= 10
        assert f.omega == pytest.approx([0.0, -0.1 * float(np.mean(ks)), 0.0])
    assert got[2].truth is not None and got[2].truth.x == 7.0
    assert got[2].truth.yaw == pytest.approx(0.7)
    bag_time = list(RosbagPlatform(RosbagConfig(path=str(bag), time="bag", stop=2)).frames())
    assert [f.t for f in bag_time] == pytest.approx([t + 0.005 for t in stamps()[:2]], abs=1e-9)


def test_rosbag_reads_single_storage_file(images: list[np.ndarray], tmp_path: Path) -> None:
    from tauframe.plugins.platforms.rosbag import RosbagConfig, RosbagPlatform

    bag = write_bag(tmp_path / "b", "sqlite3", raw_frames(images))
    frames = list(RosbagPlatform(RosbagConfig(path=str(bag / "b.db3"))).frames())
    assert len(frames) == N


def _platform(path: Path, **kw: Any) -> Any:
    from tauframe.plugins.platforms.rosbag import RosbagConfig, RosbagPlatform

    return RosbagPlatform(RosbagConfig(path=str(path), **kw))


def test_rosbag_errors_missing_path_and_not_a_bag(tmp_path: Path) -> None:
    with pytest.raises(DataError, match=r"platform.path: .*nope: no such file or directory"):
        _platform(tmp_path / "nope")
    with pytest.raises(DataError, match="not a rosbag2 bag \\(expected a directory with metadata"):
        _platform(tmp_path)


def test_rosbag_errors_topics(images: list[np.ndarray], tmp_path: Path) -> None:
    frames = raw_frames(images)
    imu = [(100.0, imu_msg(100.0, 0.0))]
    bag = write_bag(tmp_path / "bag", "mcap", frames, extra={"/imu": ("sensor_msgs/msg/Imu", imu)})
    with pytest.raises(
        DataError,
        match=r"platform.image_topic: topic '/cam' is not in the bag .*\(topics: /camera/image_raw"
        r" \[sensor_msgs/msg/Image\], /imu \[sensor_msgs/msg/Imu\]\)",
    ):
        _platform(bag, image_topic="/cam")
    with pytest.raises(
        DataError,
        match=r"platform\.odometry_topic: topic /imu is sensor_msgs/msg/Imu, expected nav_msgs",
    ):
        _platform(bag, odometry_topic="/imu")
    with pytest.raises(DataError, match=r"no message in start=20 stop=None \(8 messages\)"):
        _platform(bag, start=20)


def test_rosbag_error_empty_topic(tmp_path: Path) -> None:
    bag = write_bag(tmp_path / "bag", "sqlite3", [])
    with pytest.raises(DataError, match="topic /camera/image_raw has no messages"):
        _platform(bag)


def test_rosbag_error_unsupported_encoding(images: list[np.ndarray], tmp_path: Path) -> None:
    bag = write_bag(tmp_path / "bag", "mcap", [(100.0, image_msg(100.0, images[0], "bayer_rggb8"))])
    with pytest.raises(
        DataError, match=r"/camera/image_raw: frame 0: unsupported image encoding 'bayer_rggb8'"
    ):
        list(_platform(bag).frames())


@pytest.mark.parametrize(("storage", "suffix"), [("mcap", ".mcap"), ("sqlite3", ".db3")])
def test_rosbag_error_truncated_file(
    storage: str, suffix: str, images: list[np.ndarray], tmp_path: Path
) -> None:
    bag = write_bag(tmp_path / "bag", storage, raw_frames(images))
    file = bag / f"bag{suffix}"
    file.write_bytes(file.read_bytes()[: file.stat().st_size // 2])
    with pytest.raises(
        DataError, match=r"bag: cannot read the bag, truncated or corrupt\? \("
    ) as err:
        list(_platform(bag).frames())
    assert "\n" not in str(err.value)


def test_rosbag_colour_frames_turn_grey(images: list[np.ndarray], tmp_path: Path) -> None:
    rgb = np.dstack([images[0], images[0] // 2, 255 - images[0]])
    bag = write_bag(tmp_path / "bag", "mcap", [(100.0, image_msg(100.0, rgb, "rgb8"))])
    (frame,) = list(_platform(bag).frames())
    assert np.array_equal(frame.image, cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY))
    assert math.isclose(frame.camera.fx, 160 / math.tan(math.radians(30)))


def test_rosbag_passes_the_platform_conformance_run(
    images: list[np.ndarray], tmp_path: Path
) -> None:
    from tauframe.plugins.platforms.rosbag import RosbagConfig, RosbagPlatform

    from tauframe.testing import check_platform

    bag = write_bag(tmp_path / "bag", "mcap", raw_frames(images))
    check_platform(RosbagPlatform, RosbagConfig(path=str(bag)))
