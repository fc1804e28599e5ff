"""``tauframe run --record``: a run as a ROS 2 recording that Foxglove and ``ros2 bag`` open.

A listener for :meth:`Pipeline.run`, like :class:`tauframe.io.runlog.RunLog`: every
frame becomes standard messages only (nothing a viewer needs a tauframe package
for), written with ``rosbags``:

========================  ==============================  =================================
topic                     type                            content
========================  ==============================  =================================
/tauframe/image           sensor_msgs/Image (mono8)       the camera frame the pipeline saw
/tauframe/cmd_vel         geometry_msgs/TwistStamped      the command (v, u)
/tauframe/tau             std_msgs/Float32MultiArray      2 x N: tau per ROI (NaN = none),
                                                          feature count per ROI
/tauframe/law             std_msgs/String                 the steering law in use
/tauframe/phase           std_msgs/String                 sense / act
/tauframe/env             std_msgs/String                 the supervisor's environment class
/tauframe/pose            geometry_msgs/PoseStamped       the pose, when the platform knows it
========================  ==============================  =================================

The tau array's layout names its axes: ``dim[0].label`` is ``"tau,count"`` and
``dim[1].label`` lists the ROI names in column order. Message stamps and bag times
are the frame times. ``FILE.mcap`` gives a single MCAP file; any other path a
rosbag2 directory (MCAP storage, metadata.yaml).
"""

from __future__ import annotations

import math
import os
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from tauframe.core.pipeline import FrameResult
from tauframe.errors import UserError
from tauframe.io.salvage import hold_lock, recover_partial
from tauframe.io.writable import writing
from tauframe.ros.convert import quaternion_from_yaw, s_to_stamp

PREFIX = "/tauframe"
TYPES = {
    "image": "sensor_msgs/msg/Image",
    "cmd_vel": "geometry_msgs/msg/TwistStamped",
    "tau": "std_msgs/msg/Float32MultiArray",
    "law": "std_msgs/msg/String",
    "phase": "std_msgs/msg/String",
    "env": "std_msgs/msg/String",
    "pose": "geometry_msgs/msg/PoseStamped",
}


class Recorder:
    """Writes each :class:`FrameResult` as ROS 2 messages; :meth:`close` finishes the file."""

    def __init__(
        self,
        path: Path | str,
        camera_frame: str = "camera_optical_frame",
        base_frame: str = "base_link",
        world_frame: str = "odom",
    ) -> None:
        try:
            from rosbags.rosbag2 import StoragePlugin, Writer
            from rosbags.typesys import Stores, get_typestore
        except ImportError:
            raise UserError(
                "--record needs the rosbags package: pip install 'tauframe[ros]'"
            ) from None
        self.path = Path(path)
        if self.path.exists():
            raise UserError(f"--record {self.path}: exists already; choose a new path")
        self.single_file = self.path.suffix == ".mcap"
        bag_dir = (
            self.path.with_name(self.path.name + ".partial") if self.single_file else self.path
        )
        if not self.path.parent.is_dir():
            what = "is not a folder" if self.path.parent.exists() else "does not exist"
            raise UserError(f"--record {self.path}: folder {self.path.parent} {what}")
        if bag_dir.exists() and self.single_file:
            recover_partial(self.path, bag_dir)  # a killed recording's: recovered or refused
        elif bag_dir.exists():
            raise UserError(f"--record {self.path}: {bag_dir} exists (an unfinished recording?)")
        self.frames = {"camera": camera_frame, "base": base_frame, "world": world_frame}
        self._ts = get_typestore(Stores.ROS2_JAZZY)
        self._bag_dir = bag_dir
        self._writer: Any = Writer(bag_dir, version=9, storage_plugin=StoragePlugin.MCAP)
        with writing("--record", self.path):  # /proc, read-only, immutable, a file in the way
            self._writer.open()
        self._lock = hold_lock(bag_dir) if self.single_file else None
        self._conns: dict[str, Any] = {}
        self.count = 0

    def _write(self, key: str, msg: Any, t_ns: int) -> None:
        conn = self._conns.get(key)
        if conn is None:
            conn = self._writer.add_connection(f"{PREFIX}/{key}", TYPES[key], typestore=self._ts)
            self._conns[key] = conn
        self._writer.write(conn, t_ns, self._ts.serialize_cdr(msg, TYPES[key]))

    def __call__(self, r: FrameResult) -> None:
        T = self._ts.types
        t = max(r.frame.t, 0.0)
        sec, nanosec = s_to_stamp(t)
        t_ns = sec * 1_000_000_000 + nanosec

        def header(frame_id: str) -> Any:
            stamp = T["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec)
            return T["std_msgs/msg/Header"](stamp=stamp, frame_id=frame_id)

        def text(value: str) -> Any:
            return T["std_msgs/msg/String"](data=value)

        image = np.ascontiguousarray(r.frame.image)
        h, w = image.shape[:2]
        self._write(
            "image",
            T["sensor_msgs/msg/Image"](
                header=header(self.frames["camera"]),
                height=h,
                width=w,
                encoding="mono8",
                is_bigendian=0,
                step=w,
                data=image.reshape(-1),
            ),
            t_ns,
        )
        cmd = r.decision.command
        vec = T["geometry_msgs/msg/Vector3"]
        twist = T["geometry_msgs/msg/Twist"](
            linear=vec(x=cmd.v, y=0.0, z=0.0), angular=vec(x=0.0, y=0.0, z=cmd.u)
        )
        self._write(
            "cmd_vel",
            T["geometry_msgs/msg/TwistStamped"](header=header(self.frames["base"]), twist=twist),
            t_ns,
        )
        self._write("tau", self._tau(r), t_ns)
        self._write("law", text(cmd.law), t_ns)
        self._write("phase", text(cmd.phase), t_ns)
        self._write("env", text(r.decision.env), t_ns)
        truth = r.frame.truth
        if (
            truth is not None
            and truth.x is not None
            and truth.y is not None
            and truth.yaw is not None
        ):
            qx, qy, qz, qw = quaternion_from_yaw(truth.yaw)
            pose = T["geometry_msgs/msg/Pose"](
                position=T["geometry_msgs/msg/Point"](x=truth.x, y=truth.y, z=0.0),
                orientation=T["geometry_msgs/msg/Quaternion"](x=qx, y=qy, z=qz, w=qw),
            )
            self._write(
                "pose",
                T["geometry_msgs/msg/PoseStamped"](header=header(self.frames["world"]), pose=pose),
                t_ns,
            )
        self.count += 1

    def _tau(self, r: FrameResult) -> Any:
        T = self._ts.types
        names = list(r.readings)
        values = [
            r.readings[n].value if r.readings[n].value is not None else math.nan for n in names
        ]
        counts = [float(r.readings[n].count) for n in names]
        dim = T["std_msgs/msg/MultiArrayDimension"]
        n = len(names)
        layout = T["std_msgs/msg/MultiArrayLayout"](
            dim=[
                dim(label="tau,count", size=2, stride=2 * n),
                dim(label=",".join(names), size=n, stride=n),
            ],
            data_offset=0,
        )
        data = np.array(values + counts, dtype=np.float32)
        return T["std_msgs/msg/Float32MultiArray"](layout=layout, data=data)

    def close(self) -> Path:
        """Finish the recording (also after an interrupted run); returns its path."""
        if self._writer is None:
            return self.path
        writer, self._writer = self._writer, None
        writer.close()
        if self.single_file:
            (self._bag_dir / f"{self._bag_dir.name}.mcap").replace(self.path)
            shutil.rmtree(self._bag_dir)
        if self._lock is not None:
            os.close(self._lock)
            self._lock = None
        return self.path
