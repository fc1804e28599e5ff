"""The ``pybullet`` platform: a closed-loop episode in a generated world.

Time is the platform's own clock: frame k is rendered at t = k / fps, after which
the pipeline's command (``apply``) drives the robot for the next 1 / fps. The flow
the pipeline measures at frame k therefore comes from the motion between k-1 and
k, and the frame's truth (``omega``, ``v_forward``) describes that same motion.
The episode ends at the goal line, at a collision (the path the robot's centre
swept since the last frame came closer to a wall than its radius, or any contact of
the dynamic body; a goal line crossed after such a point does not count) or at
``max_time_s``. A world the robot does not fit in (narrower than its diameter, a
start pose within its radius of a wall) is refused when the platform is built and by
``tauframe validate`` (:meth:`PybulletPlatform.check`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from types import TracebackType
from typing import Any, ClassVar, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from tauframe.core.types import CameraAim, Command, FloatArray, Frame, IntArray, Motion, Truth
from tauframe.errors import ConfigError, UserError

from . import camera as cam
from .episode import Episode
from .materials import VERSION as MATERIALS_VERSION
from .materials import check_images, image_digests
from .meshes import cache_key, cache_root, use_folder
from .pan import PanJoint
from .renderer import Connection, connect
from .robot import RobotConfig, SkidSteer, Unicycle
from .scene import Scene
from .textures import TextureConfig, shape_density
from .tiles import check_textures
from .worlds import World, WorldConfig, build_world


class PybulletConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    seed: int = Field(0, ge=0, description="textures and start jitter")
    world: WorldConfig = Field(default_factory=WorldConfig)
    texture: TextureConfig = Field(default_factory=TextureConfig)
    camera: cam.CameraConfig = Field(default_factory=cam.CameraConfig)
    robot: RobotConfig = Field(default_factory=RobotConfig)
    renderer: Literal["auto", "egl", "tiny"] = "auto"
    egl_texturing: Literal["projective", "uv"] = Field(
        "projective", description="projective: same walls, no shadow pass (EGL only)"
    )
    gui: bool = Field(False, description="open pybullet's own window (needs a display)")
    max_time_s: float = Field(120.0, gt=0.0, description="episode time limit (sim time)")
    segmentation: bool = Field(False, description="render the per-pixel body mask as truth")
    cache_dir: str | None = Field(None, description="textures and meshes; default ~/.cache")


def start_pose(c: PybulletConfig, world: World) -> tuple[float, float, float]:
    """The world's start pose moved by the configured and seeded (jitter) offsets."""
    r = c.robot
    rng = np.random.default_rng([c.seed, 7])
    offset = r.start_offset_m + rng.uniform(-1, 1) * r.jitter_offset_m
    dyaw = r.start_yaw_rad + rng.uniform(-1, 1) * r.jitter_yaw_rad
    x, y, yaw = world.start
    return x - offset * math.sin(yaw), y + offset * math.cos(yaw), yaw + dyaw


def check_fit(c: PybulletConfig, world: World, start: tuple[float, float, float]) -> None:
    """A robot that cannot fit (a corridor narrower than it, a start pose in or
    against a wall) would "collide" at its first frame with exit 0: refused here."""
    radius = c.robot.radius_m
    if world.width is not None and world.width < 2 * radius:
        where = f"{c.world.file}: width_m" if c.world.file else "platform.world.width_m"
        raise ConfigError(
            [
                f"{where}: {world.width:g} m is narrower than the robot"
                f" ({2 * radius:g} m across: platform.robot.radius_m = {radius:g})"
            ]
        )
    clutter = c.world.clutter
    if (clutter.boxes or clutter.pillars) and clutter.min_gap_m < 2 * radius:
        raise ConfigError(
            [
                f"platform.world.clutter.min_gap_m: {clutter.min_gap_m:g} m would let clutter"
                f" close the way to less than the robot ({2 * radius:g} m across:"
                f" platform.robot.radius_m = {radius:g})"
            ]
        )
    clearance = world.wall_distance(start[0], start[1])
    if clearance < radius:
        where = f"{c.world.file}: start" if c.world.file else "platform.robot.start_offset_m"
        raise ConfigError(
            [
                f"{where}: the start pose ({start[0]:.3g}, {start[1]:.3g}) is {clearance:.3g} m"
                f" from a wall, closer than the robot's radius {radius:g} m (with its"
                f" start offset and jitter up to {c.robot.jitter_offset_m:g} m)"
            ]
        )


@dataclass(frozen=True)
class SimTruth(Truth):
    """Truth plus what only a simulator knows; ``speed`` and ``yaw_rate`` are the
    robot's over the step that ended at this frame."""

    speed: float = 0.0
    yaw_rate: float = 0.0
    velocity: FloatArray | None = None  # of the robot's turning centre, world frame
    wall_distance: float = math.inf
    lateral_offset: float | None = None
    segmentation: IntArray | None = None
    #: the camera's pan joint (rad, rad/s, left positive; None without a joint): the
    #: angle at this frame and the mean rate over the step that ended here
    pan: float | None = None
    pan_rate: float | None = None


class PybulletPlatform:
    name: ClassVar[str] = "pybullet"
    Config: ClassVar[type[BaseModel]] = PybulletConfig

    def __init__(self, config: PybulletConfig) -> None:
        self.config = c = config
        self.world: World = build_world(c.world, c.seed)
        self.camera = cam.intrinsics(c.camera)
        self.start = start_pose(c, self.world)
        check_fit(c, self.world, self.start)
        check_textures(self.world, c.texture, c.world)  # a 1e12 m wall: refused, not built
        check_images(c.texture)
        self.total_frames: int | None = math.ceil(c.max_time_s * c.camera.fps) + 1
        self.episode = Episode(self.world, c.robot.radius_m)
        self._conn: Connection | None = None
        self._scene: Scene | None = None
        self._robot: Unicycle | SkidSteer | None = None
        self._marker: int | None = None
        self._cmd = (0.0, 0.0)
        self._noise = np.random.default_rng([c.seed, 11])
        self._R_bc = cam.camera_rotation(0.0, c.camera.pitch_rad)
        #: whether the camera has a pan joint the gaze can steer (:meth:`aim`)
        self.pan_joint = c.camera.pan.enabled
        self._pan = PanJoint(c.camera.pan)
        self._pan_rate = 0.0
        self._renderer: str | None = None  # known once entered, kept after exit
        self._renderer_note: str | None = None

    @classmethod
    def check(cls, config: PybulletConfig) -> None:
        """What ``tauframe validate`` checks without connecting to pybullet: the world
        (a world file is read) and that the robot fits in it at its start pose."""
        world = build_world(config.world, config.seed)
        check_fit(config, world, start_pose(config, world))
        check_textures(world, config.texture, config.world)
        check_images(config.texture)

    # -- lifecycle -----------------------------------------------------------------
    def __enter__(self) -> PybulletPlatform:
        c = self.config
        self.episode = Episode(self.world, c.robot.radius_m)  # each entry: a new episode
        self._cmd = (0.0, 0.0)
        self._pan = PanJoint(c.camera.pan)
        self._pan_rate = 0.0
        self._conn = connect(c.renderer, c.gui)
        try:
            self._build_scene()
        except BaseException:
            # __exit__ does not run when __enter__ raises: close the client here
            self._conn.close()
            self._conn = None
            raise
        return self

    def _build_scene(self) -> None:
        c = self.config
        assert self._conn is not None
        self._renderer, self._renderer_note = self._conn.renderer, self._conn.note
        texturing = c.egl_texturing if self._conn.renderer == "egl" else "uv"
        key = {"world": self.world, "texture": c.texture.model_dump(), "seed": c.seed}
        key["images"] = image_digests(c.texture)  # a user's image edited in place
        if c.texture.kind == "realistic":
            key["materials_version"] = MATERIALS_VERSION  # the generator's, bumped on change
        root = cache_root(c.cache_dir) / "pybullet"
        try:
            folder = use_folder(root, cache_key({"v": 1, **key}))
        except OSError as exc:
            raise UserError(
                f"platform.cache_dir: {root}: cannot create the texture cache ({exc.strerror})"
            ) from None
        client = self._conn.client
        self._scene = Scene(client, self.world, c.texture, c.seed, folder, texturing)
        x, y, yaw = self.start
        if c.robot.model == "skid_steer":
            client.setGravity(0, 0, -9.81)
            self._robot = SkidSteer(client, c.robot.skid_steer, x, y, yaw, visible=c.gui)
        else:
            self._robot = Unicycle(x, y, yaw)
            if c.gui:
                vis = client.createVisualShape(
                    client.GEOM_CYLINDER, radius=c.robot.radius_m, length=0.2
                )
                self._marker = client.createMultiBody(0, -1, vis, [x, y, 0.1])

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.episode.finish()
        if self._conn is not None:
            self._conn.close()
        self._conn = None
        self._scene = self._robot = None  # frames() after exit: the "must be entered" error

    # -- the loop --------------------------------------------------------------------
    def frames(self) -> Iterator[Frame]:
        if self._robot is None or self._scene is None:
            raise RuntimeError("the pybullet platform must be entered (with ...) first")
        robot = self._robot
        fps = self.config.camera.fps
        dt = 1.0 / fps
        k = 0
        st = robot.state()
        self.episode.start(st.x, st.y)
        try:
            while True:
                yield self._frame(k, k * dt)
                p0 = (st.x, st.y)
                robot.step(*self._cmd, dt)
                if self.pan_joint:
                    self._pan_rate = self._pan.step(dt)
                k += 1
                st = robot.state()
                t = k * dt
                outcome = self.episode.move(p0, (st.x, st.y), t, robot.path)
                if outcome is None and robot.in_contact(self._scene.wall_bodies):
                    outcome = self.episode.outcome = "collision"
                if outcome is None and t >= self.config.max_time_s - 1e-9:
                    outcome = self.episode.outcome = "timeout"
                if outcome is not None:
                    return
        finally:
            self.episode.finish()

    def _frame(self, k: int, t: float) -> Frame:
        assert self._robot is not None and self._scene is not None and self._conn is not None
        c = self.config
        st = self._robot.state()
        pan = self._pan.angle if self.pan_joint else 0.0
        R = st.R @ cam.pan_rotation(pan) @ self._R_bc if self.pan_joint else st.R @ self._R_bc
        base = np.array([st.x, st.y, st.z])
        lever = st.R @ np.array([c.camera.forward_m, 0.0, c.camera.height_m])
        eye = base + lever
        start = time.perf_counter()
        renderer = "egl" if self._conn.renderer in ("egl", "gui") else "tiny"
        grey, buf, seg = self._scene.render(
            c.camera.width,
            c.camera.height,
            cam.view_matrix(R, eye),
            cam.projection_matrix(self.camera, c.camera.near_m, c.camera.far_m, renderer),
            self._conn.render_flag,
            c.segmentation,
        )
        self.episode.frame(time.perf_counter() - start)
        if c.camera.noise_std > 0:
            noisy = grey + self._noise.normal(0.0, c.camera.noise_std, grey.shape)
            grey = np.clip(np.rint(noisy), 0, 255).astype(np.uint8)
        velocity = st.velocity + np.cross(st.omega, lever)
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R, eye
        truth = SimTruth(
            x=st.x,
            y=st.y,
            yaw=st.yaw,
            v_forward=float(velocity @ R[:, 2]),
            depth=cam.linear_depth(buf, c.camera.near_m, c.camera.far_m),
            T_world_cam=T,
            speed=float(st.velocity @ st.R[:, 0]),
            velocity=st.velocity,
            yaw_rate=float(st.omega[2]),
            wall_distance=self.world.wall_distance(st.x, st.y),
            lateral_offset=self.world.straight_offset(st.x, st.y),
            segmentation=seg,
            pan=pan if self.pan_joint else None,
            pan_rate=self._pan_rate if self.pan_joint else None,
        )
        # the camera turns with the body and, relative to it, about the body's z
        w_cam = st.omega + st.R[:, 2] * self._pan_rate if self.pan_joint else st.omega
        omega: FloatArray = R.T @ w_cam
        if c.gui:
            client = self._conn.client
            if self._marker is not None:
                client.resetBasePositionAndOrientation(
                    self._marker, [st.x, st.y, 0.1], [0, 0, 0, 1]
                )
            client.resetDebugVisualizerCamera(4.0, math.degrees(st.yaw) - 90, -40, [st.x, st.y, 0])
        # an ideal gyro: the body's yaw rate over the step that ended here (what a
        # robot's IMU or wheel odometry reports), for the supervisor's control
        # and the pan joint's encoder, which a real pan unit reports too
        motion = Motion(
            yaw_rate=float(st.omega[2]),
            pan=pan if self.pan_joint else None,
            pan_rate=self._pan_rate if self.pan_joint else None,
        )
        # and ideal odometry of the lens (the body's velocity plus the lever arm's
        # swing, in camera coordinates): where ``foe.source: velocity`` puts the FOE
        lens_velocity: FloatArray = R.T @ velocity
        return Frame(
            k, t, grey, self.camera, omega=omega, truth=truth, motion=motion, velocity=lens_velocity
        )

    def apply(self, command: Command) -> None:
        self._cmd = (float(command.v), float(command.u))

    def aim(self, aim: CameraAim) -> None:
        """The gaze's command to the pan joint for the next step (needs
        ``camera.pan.enabled``; the pipeline checks ``pan_joint`` first)."""
        if not self.pan_joint:
            raise RuntimeError("this pybullet platform has no pan joint (camera.pan.enabled)")
        self._pan.set(float(aim.rate), None if aim.angle is None else float(aim.angle))

    # -- reporting ---------------------------------------------------------------------
    def facts(self) -> Mapping[str, Any]:
        c = self.config
        k = self.camera
        facts: dict[str, Any] = {
            "type": self.name,
            "open_loop": False,
            "renderer": self._renderer,
            "renderer_note": self._renderer_note,
            "texturing": self._scene.texturing if self._scene is not None else None,
            "seed": c.seed,
            "size": [c.camera.width, c.camera.height],
            "fps": c.camera.fps,
            "intrinsics": {"fx": k.fx, "fy": k.fy, "cx": k.cx, "cy": k.cy},
            "camera_height_m": c.camera.height_m,
            "camera_pitch_rad": c.camera.pitch_rad,
            "camera_pan_joint": c.camera.pan.enabled,
            "robot": c.robot.model,
            "robot_radius_m": c.robot.radius_m,
            "start_pose": [round(v, 4) for v in self.start],
            "texture": c.texture.kind,
            "shapes_per_m2": round(shape_density(c.texture), 4),
            "cache": str(self._scene.folder) if self._scene is not None else None,
        }
        facts.update(self.world.facts())
        return facts

    def metrics(self) -> Mapping[str, Any]:
        return {**self.episode.metrics(), "renderer": self._renderer}
