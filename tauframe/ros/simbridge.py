"""``tauframe sim-bridge CONFIG``: a simulated robot that is a ROS 2 robot on the wire.

It reads the same config as the robot end (``platform: {type: jackal, ...}``): the
topics, QoS and domain of the wire, and under ``platform.sim`` the platform config
of the simulated robot (``{type: pybullet, ...}``), which it builds through the
registry and drives through the Platform protocol only (frames, apply, metrics).
Each frame goes out as sensor_msgs/Image (plus nav_msgs/Odometry and sensor_msgs/Imu
from the simulator's truth), each received Twist is applied, and the episode's
metrics are printed (and written to ``--out``) at the end. A simulated camera pan
joint (``platform.sim.camera.pan.enabled``) is exposed as a ROS 2 pan-tilt unit is:
its state on ``topics.joint_states`` (sensor_msgs/JointState, joint
``pan_joint``), its position command taken from ``topics.pan_command``
(std_msgs/Float64), reached by the next frame within the joint's limits.

``tauframe run CONFIG`` in another process (or a ROS 2 node on another machine)
is then the robot's brain; nothing but DDS samples passes between them. In
lockstep mode (the default) the simulator waits for the command answering each
frame, so a slow perception step slows the simulation instead of changing it.
"""

from __future__ import annotations

import json
import math
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from pydantic import BaseModel, ValidationError

from tauframe.core.stages import Platform
from tauframe.core.types import CameraAim, Command, Frame
from tauframe.errors import ConfigError, UserError
from tauframe.ros.convert import camera_from_base, quaternion_from_yaw, s_to_stamp
from tauframe.ros.settings import Wire

if TYPE_CHECKING:
    from tauframe.config.settings import PipelineConfig
    from tauframe.extend.registry import Registry


@dataclass(frozen=True)
class BridgeOptions:
    """``tauframe sim-bridge``'s options besides the config (same defaults)."""

    out: Path | None = None  # also write the episode metrics to this JSON file
    realtime: bool = False  # the simulator's frame rate, not lockstep
    step_timeout_s: float = 2.0  # lockstep: zero velocity without a command within this
    connect_timeout_s: float = 30.0  # give up without a robot on the camera topic
    quiet: bool = False  # do not print the metrics


def sim_platform(config: PipelineConfig, registry: Registry, source: str) -> tuple[Wire, Platform]:
    """The wire settings and the simulated platform of a robot config."""
    from tauframe.config.model import format_errors, tagged_config

    wire = config.platform
    if not isinstance(wire, Wire):
        raise UserError(
            f"{source}: platform.type: sim-bridge needs a ROS 2 robot platform (jackal),"
            f" not {wire.type!r}"
        )
    sim = getattr(wire, "sim", None)
    if not isinstance(sim, dict) or "type" not in sim:
        raise ConfigError(
            [
                f"{source}: platform.sim: sim-bridge needs the simulated robot's platform"
                " config here, e.g. sim: {type: pybullet, world: corridor}"
            ]
        )
    try:
        info = registry.get("platform", sim["type"])
    except KeyError as exc:
        raise ConfigError([f"{source}: platform.sim.type: {exc.args[0]}"]) from None
    model: type[BaseModel] = tagged_config(info)
    try:
        sim_config = model.model_validate(sim)
    except ValidationError as exc:
        lines = format_errors(source, sim, exc, model, None)
        raise ConfigError(
            [line.replace(f"{source}: ", f"{source}: platform.sim.", 1) for line in lines]
        ) from None
    return wire, info.cls(sim_config)


class Bridge:
    """Publishes a simulated robot's sensors and applies the commands it receives."""

    def __init__(
        self,
        wire: Wire,
        platform: Platform,
        lockstep: bool = True,
        step_timeout_s: float = 2.0,
        connect_timeout_s: float = 30.0,
        max_missed: int = 5,
    ) -> None:
        self.wire = wire
        self.platform = platform
        self.lockstep = lockstep
        self.step_timeout_s = step_timeout_s
        self.connect_timeout_s = connect_timeout_s
        self.max_missed = max_missed
        rpy = getattr(wire, "camera_rpy_deg", (0.0, 0.0, 0.0))
        self.R_cam_base = camera_from_base(rpy)
        self.stats = {"frames_published": 0, "commands_received": 0, "command_timeouts": 0}
        self.robot_lost = False

    def run(self) -> dict[str, Any]:
        from tauframe.ros import dds, msgs

        w = self.wire
        session = dds.Session(w.domain_id, w.dds)
        try:
            t = w.topics
            compressed = t.image_format == "compressed"
            image_type = msgs.CompressedImage if compressed else msgs.Image
            self._image = session.writer(t.image, image_type, w.qos.image)
            state = w.qos.state
            self._odom = session.writer(t.odometry, msgs.Odometry, state) if t.odometry else None
            self._imu = session.writer(t.imu, msgs.Imu, state) if t.imu else None
            cmd_type = msgs.TwistStamped if w.cmd_type == "twist_stamped" else msgs.Twist
            self._cmd = session.reader(t.cmd_vel, cmd_type, w.qos.cmd_vel)
            panned = bool(getattr(self.platform, "pan_joint", False))
            self._joints = (
                session.writer(t.joint_states, msgs.JointState, state)
                if panned and t.joint_states
                else None
            )
            self._pan = (
                session.reader(t.pan_command, msgs.Float64, w.qos.cmd_vel)
                if panned and t.pan_command
                else None
            )
            with self.platform as sim:
                self._connect()
                self._loop(sim)
                metrics = dict(sim.metrics())
        finally:
            # writers keep their topic and participant alive: drop them before closing
            for name in ("_image", "_odom", "_imu", "_cmd", "_joints", "_pan"):
                self.__dict__.pop(name, None)
            session.close()
        return {**metrics, **self.stats, "robot_lost": self.robot_lost}

    def _connect(self) -> None:
        from tauframe.ros import dds

        ok = dds.wait_matched(self._image.get_matched_subscriptions, self.connect_timeout_s)
        if ok and self.lockstep:
            ok = dds.wait_matched(self._cmd.matched, self.connect_timeout_s)
        if not ok:
            raise UserError(
                f"sim-bridge: no robot on {self.wire.topics.image} / {self.wire.topics.cmd_vel}"
                f" (domain {self.wire.domain_id}) within {self.connect_timeout_s:g} s;"
                " start `tauframe run` with the same config"
            )

    def _loop(self, sim: Platform) -> None:
        command = Command.stop("bridge")
        missed = 0
        wall0: float | None = None
        t0 = 0.0
        for frame in sim.frames():
            if not self.lockstep:
                if wall0 is None:
                    wall0, t0 = time.monotonic(), frame.t
                delay = wall0 + (frame.t - t0) - time.monotonic()
                if delay > 0:
                    time.sleep(delay)
            if self.stats["frames_published"] == 0:
                warning = camera_mismatch(self.wire, frame)
                if warning:
                    print(warning, file=sys.stderr)
            self._take()  # anything older than this frame is not an answer to it
            self._publish(frame)
            if self.lockstep:
                received = self._wait(self.step_timeout_s)
                if received is None:
                    self.stats["command_timeouts"] += 1
                    missed += 1
                    command = Command.stop("bridge", "timeout")
                else:
                    missed = 0
                    command = received
                if missed >= self.max_missed:
                    self.robot_lost = True
                    return
            else:
                latest = self._take()
                command = latest if latest is not None else command
            sim.apply(command)
            self._aim(sim, frame)

    def _aim(self, sim: Platform, frame: Frame) -> None:
        """The newest pan position command, as a ramp that reaches it by the next
        frame (the joint's own rate and acceleration limits still apply)."""
        if self._pan is None:
            return
        samples = self._pan.take()
        if not samples and self.lockstep:
            # sent just before the velocity command that answered this frame
            self._pan.wait(0.05)
            samples = self._pan.take()
        if not samples:
            return
        self.stats["pan_commands_received"] = self.stats.get("pan_commands_received", 0) + len(
            samples
        )
        target = float(samples[-1].data)
        if not math.isfinite(target):
            return
        pan = frame.motion.pan if frame.motion is not None else None
        fps = getattr(getattr(getattr(sim, "config", None), "camera", None), "fps", None)
        dt = 1.0 / fps if isinstance(fps, int | float) and fps > 0 else 0.0
        rate = (target - pan) / dt if pan is not None and dt > 0 else 0.0
        getattr(sim, "aim")(CameraAim(rate, target))  # noqa: B009 (pan_joint checked)

    def _take(self) -> Command | None:
        samples = self._cmd.take()
        if not samples:
            return None
        self.stats["commands_received"] += len(samples)
        last = samples[-1]
        twist = last.twist if self.wire.cmd_type == "twist_stamped" else last
        return Command(float(twist.linear.x), float(twist.angular.z), "ros2", "")

    def _wait(self, timeout_s: float) -> Command | None:
        deadline = time.monotonic() + timeout_s
        while True:
            got = self._take()
            if got is not None:
                return got
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            self._cmd.wait(left)

    def _publish(self, frame: Frame) -> None:
        from tauframe.ros import msgs

        w = self.wire
        sec, ns = s_to_stamp(frame.t)
        stamp = msgs.Time(sec, ns)
        omega_base = self.R_cam_base.T @ frame.omega if frame.omega is not None else None
        motion = frame.motion
        pan = motion.pan if motion is not None else None
        if omega_base is not None and pan is not None:
            # the camera's omega includes the pan: the body's is without it
            c, s = math.cos(pan), math.sin(pan)
            base_from_head = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
            omega_base = base_from_head @ omega_base
            if motion is not None and motion.pan_rate is not None:
                omega_base[2] -= motion.pan_rate
        truth = frame.truth
        if self._odom is not None and truth is not None and truth.x is not None:
            yaw = truth.yaw or 0.0
            q = msgs.Quaternion(*quaternion_from_yaw(yaw))
            wz = float(omega_base[2]) if omega_base is not None else 0.0
            self._odom.write(
                msgs.Odometry(
                    msgs.Header(stamp, w.frames.odom),
                    w.frames.base,
                    msgs.PoseWithCovariance(msgs.Pose(msgs.Point(truth.x, truth.y or 0.0, 0.0), q)),
                    msgs.TwistWithCovariance(
                        msgs.Twist(
                            msgs.Vector3(self._speed(truth, pan), 0.0, 0.0),
                            msgs.Vector3(0.0, 0.0, wz),
                        )
                    ),
                )
            )
        if self._imu is not None and omega_base is not None:
            self._imu.write(
                msgs.Imu(
                    msgs.Header(stamp, w.frames.base),
                    angular_velocity=msgs.Vector3(*(float(v) for v in omega_base)),
                )
            )
        if self._joints is not None and pan is not None and motion is not None:
            rate = [float(motion.pan_rate)] if motion.pan_rate is not None else []
            self._joints.write(
                msgs.JointState(msgs.Header(stamp, w.frames.base), [w.pan_joint], [pan], rate)
            )
        self._image.write(self._image_msg(frame, msgs.Header(stamp, w.frames.camera)))
        self.stats["frames_published"] += 1

    @staticmethod
    def _speed(truth: Any, pan: float | None) -> float:
        """The body's forward speed: along the optical axis for a fixed camera (as
        before), the simulator's body speed when the camera pans off the body's axis."""
        speed = getattr(truth, "speed", None) if pan is not None else None
        return float(speed) if speed is not None else float(truth.v_forward or 0.0)

    def _image_msg(self, frame: Frame, header: Any) -> Any:
        from tauframe.ros import msgs

        if self.wire.topics.image_format == "compressed":
            import cv2

            ok, png = cv2.imencode(".png", frame.image)
            if not ok:
                raise RuntimeError("OpenCV could not encode a PNG")
            return msgs.CompressedImage(header, "png", png)
        h, w = frame.image.shape[:2]
        return msgs.Image(header, h, w, "mono8", 0, w, frame.image)


def camera_mismatch(wire: Any, frame: Frame) -> str | None:
    """A warning when the robot end's intrinsics differ from what the simulator renders."""
    cam = getattr(wire, "camera", None)
    fx = cam.fx if cam is not None else None
    if fx is None and hasattr(wire, "hfov_deg"):
        fx = (frame.camera.width / 2) / math.tan(math.radians(wire.hfov_deg) / 2)
    if fx is None or abs(fx / frame.camera.fx - 1) < 0.01:
        return None
    return (
        f"sim-bridge: warning: the robot end assumes fx={fx:.1f} px (platform.camera/hfov_deg),"
        f" the simulator renders fx={frame.camera.fx:.1f} px"
    )


def sim_bridge_command(config_path: Path, sets: Sequence[str], opts: BridgeOptions) -> int:
    """``tauframe sim-bridge``: 0 at the episode's end, 3 when the robot stopped
    answering, 130 when interrupted."""
    from tauframe.config.model import load
    from tauframe.extend import manager
    from tauframe.session import sigterm_as_interrupt

    registry = manager.load_registry()
    source = str(config_path)
    config = load(config_path, registry, sets)
    wire, platform = sim_platform(config, registry, source)
    if opts.step_timeout_s <= 0 or opts.connect_timeout_s <= 0:
        raise UserError("--step-timeout and --connect-timeout must be > 0")
    bridge = Bridge(
        wire,
        platform,
        lockstep=not opts.realtime,
        step_timeout_s=opts.step_timeout_s,
        connect_timeout_s=opts.connect_timeout_s,
    )
    try:
        with sigterm_as_interrupt():
            metrics = bridge.run()
    except KeyboardInterrupt:
        print("sim-bridge: interrupted", file=sys.stderr)
        return 130
    text = json.dumps(metrics, indent=2, default=str)
    if opts.out is not None:
        opts.out.write_text(text + "\n")
    if not opts.quiet:
        print(text)
    if bridge.robot_lost:
        print(
            f"sim-bridge: the robot stopped answering ({bridge.max_missed} frames without a"
            " command); episode cut short",
            file=sys.stderr,
        )
        return 3
    return 0
