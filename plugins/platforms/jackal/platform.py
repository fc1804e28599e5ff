"""A ROS 2 robot (Clearpath Jackal or any diff-drive base) as a tauframe platform.

Frames come from the camera topic; the omega for derotation from the IMU or the
odometry, rotated into the camera frame; the pose (when there is odometry) goes into
Truth for the run log. Commands go out on the velocity topic, clamped. The robot is
stopped whenever it should not move: when frames stop (the watchdog), and on every
way out of the run, Ctrl-C included (``__exit__``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterator, Mapping
from types import TracebackType
from typing import Any, ClassVar

import numpy as np
from pydantic import BaseModel

from tauframe.core.types import (
    CameraAim,
    CameraModel,
    Command,
    Frame,
    Motion,
    Truth,
    camera_for,
    size_change,
)
from tauframe.errors import DataError
from tauframe.ros.convert import OdomSample, OmegaWindow, camera_from_base, grey_of

from .backend import Backend, make_backend
from .config import JackalConfig
from .watchdog import Watchdog

#: how long one wait for an image may block, so idle and first-frame limits are checked
POLL_S = 0.05


class JackalPlatform:
    name: ClassVar[str] = "jackal"
    Config: ClassVar[type[BaseModel]] = JackalConfig

    def __init__(self, config: JackalConfig, backend: Backend | None = None) -> None:
        self.config = config
        # chosen (and its import checked) now, so a missing ROS fails before the run starts
        self.backend: Backend = backend if backend is not None else make_backend(config)
        self.R_cam_base = camera_from_base(config.camera_rpy_deg)
        self.omega_source = config.omega_from()
        self.watchdog = Watchdog(config.watchdog_s, self._stop)
        self.frames_received = 0
        self.commands_sent = 0
        self.distance_m = 0.0
        self._speeds: list[float] = []
        self._odom: OdomSample | None = None
        self._omega = OmegaWindow()
        self._last_stamp: float | None = None
        self._open = False
        #: a camera pan joint the gaze can steer: its command topic is configured
        self.pan_joint = config.topics.pan_command is not None
        self._pan: tuple[float, float | None] | None = None  # (angle, rate) last reported
        self._pan_t: float | None = None
        self.pan_commands_sent = 0

    # --- life cycle --------------------------------------------------------------

    def __enter__(self) -> JackalPlatform:
        try:
            self.backend.open()
        except BaseException:
            self.backend.close()  # whatever part of the middleware did open
            raise
        self._open = True
        self.watchdog.start()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.watchdog.close()
        if not self._open:
            return
        try:
            self._stop()
            self.backend.flush(0.5)
        finally:
            self._open = False
            self.backend.close()

    def _stop(self) -> None:
        self.backend.publish(0.0, 0.0, self._cmd_stamp())

    def _cmd_stamp(self) -> float:
        if self.config.cmd_stamp == "image" and self._last_stamp is not None:
            return self._last_stamp
        return time.time()

    # --- frames ------------------------------------------------------------------

    def frames(self) -> Iterator[Frame]:
        c = self.config
        started = last = time.monotonic()
        camera: CameraModel | None = None
        index = 0
        while True:
            raw = self.backend.wait_image(POLL_S)
            now = time.monotonic()
            if raw is None:
                if index == 0 and now - started > c.first_frame_timeout_s:
                    raise DataError(self._no_image_message())
                if index and c.end_after_idle_s is not None and now - last > c.end_after_idle_s:
                    return
                continue
            last = now
            self.watchdog.feed()
            self.frames_received += 1
            try:
                image = grey_of(raw)
            except ValueError as exc:
                raise DataError(f"{c.topics.image}: frame {index}: {exc}") from None
            t = raw.stamp_s if c.stamp == "header" else time.time()
            if self._last_stamp is not None and t <= self._last_stamp:
                raise DataError(
                    f"{c.topics.image}: frame {index}: header stamp {t:.9f} does not advance"
                    f" past {self._last_stamp:.9f}; set platform.stamp: receipt"
                )
            self._last_stamp = t
            camera = self._camera(camera, image.shape[1], image.shape[0], index)
            omega, truth, motion = self._state()
            yield Frame(index, t, image, camera, omega=omega, truth=truth, motion=motion)
            index += 1

    def _no_image_message(self) -> str:
        c = self.config
        kind = "CompressedImage" if c.topics.image_format == "compressed" else "Image"
        return (
            f"platform.topics.image: no sensor_msgs/{kind} on {c.topics.image} (domain"
            f" {c.domain_id}, backend {c.backend}) within {c.first_frame_timeout_s:g} s;"
            " check the topic, image_format, ROS_DOMAIN_ID and network"
        )

    def _camera(self, camera: CameraModel | None, w: int, h: int, index: int) -> CameraModel:
        problem = size_change(camera, w, h)
        if problem is not None:
            raise DataError(f"{self.config.topics.image}: frame {index}: {problem}")
        return camera or camera_for(self.config.camera, self.config.hfov_deg, w, h)

    def _state(self) -> tuple[np.ndarray | None, Truth | None, Motion | None]:
        """Drain odometry and IMU queued since the last frame; the measured yaw rate
        (base z) and odometry heading go to the supervisor as ``Motion``."""
        for od in self.backend.take_odometry():
            if self._odom is not None:
                self.distance_m += math.hypot(od.x - self._odom.x, od.y - self._odom.y)
            self._odom = od
            self._speeds.append(od.v)
            if self.omega_source == "odometry":
                self._omega.add(od.omega)
        for imu in self.backend.take_imu():
            if self.omega_source == "imu":
                self._omega.add(imu.omega)
        omega_base = self._omega.take() if self.omega_source != "none" else None
        pan, pan_rate = self._joint()
        omega = None if omega_base is None else self.R_cam_base @ omega_base
        if omega_base is not None and pan is not None:
            # the camera pans about base z: base -> pan head -> mounting, plus the pan rate
            c, s = math.cos(pan), math.sin(pan)
            head_from_base = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
            spin = omega_base + np.array([0.0, 0.0, pan_rate or 0.0])
            omega = self.R_cam_base @ head_from_base @ spin
        last = self._odom
        truth = None if last is None else Truth(x=last.x, y=last.y, yaw=last.yaw, v_forward=last.v)
        yaw_rate = None if omega_base is None else float(omega_base[2])
        heading = None if last is None else float(last.yaw)
        if yaw_rate is None and heading is None and pan is None:
            return omega, truth, None
        return omega, truth, Motion(yaw_rate, heading, pan, pan_rate)

    def _joint(self) -> tuple[float | None, float | None]:
        """The pan joint's last reported angle and rate (the rate from successive
        positions where the JointState carries no velocity)."""
        for j in self.backend.take_joints():
            rate = j.velocity
            if rate is None and self._pan is not None and self._pan_t is not None:
                dt = j.stamp_s - self._pan_t
                rate = (j.position - self._pan[0]) / dt if dt > 0 else self._pan[1]
            self._pan, self._pan_t = (j.position, rate), j.stamp_s
        return self._pan if self._pan is not None else (None, None)

    # --- commands ----------------------------------------------------------------

    def apply(self, command: Command) -> None:
        c = self.config
        v = min(max(command.v, -c.max_v), c.max_v)
        u = min(max(command.u, -c.max_u), c.max_u)
        self.backend.publish(v, u, self._cmd_stamp())
        self.commands_sent += 1

    def aim(self, aim: CameraAim) -> None:
        """The gaze's pan command, as a position (the pan unit's own controller
        follows it): the angle to reach by the next frame, else the last reported."""
        angle = aim.angle
        if angle is None:
            angle = self._pan[0] if self._pan is not None else 0.0
        self.backend.publish_pan(angle)
        self.pan_commands_sent += 1

    def facts(self) -> Mapping[str, Any]:
        c = self.config
        return {
            "type": self.name,
            "open_loop": False,
            "domain_id": c.domain_id,
            "topics": c.topics.model_dump(),
            "cmd_type": c.cmd_type,
            "omega_source": self.omega_source,
            **self.backend.describe(),
        }

    def metrics(self) -> Mapping[str, Any]:
        return {
            "frames_received": self.frames_received,
            "images_dropped": self.backend.dropped,
            "commands_sent": self.commands_sent,
            "pan_commands_sent": self.pan_commands_sent,
            "watchdog_stops": self.watchdog.stops,
            "odometry_distance_m": round(self.distance_m, 4) if self._odom else None,
            "mean_speed_mps": round(float(np.mean(self._speeds)), 4) if self._speeds else None,
        }
