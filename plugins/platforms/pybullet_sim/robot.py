"""The robots: the paper's kinematic unicycle (exact) and a dynamic skid-steer base.

The unicycle is integrated in closed form over each frame interval (a straight
line for u = 0, a circular arc otherwise), so the trajectory is the analytic
solution of x' = v cos th, y' = v sin th, th' = u for piecewise-constant commands
and no physics step is involved: the pose is simply reset (about 1 us). Driving
it through pybullet's solver instead (resetBaseVelocity + stepSimulation) only
matches the analytic solution with zero lateral friction, so it is not done.

The skid-steer base (Jackal-sized, four velocity-controlled wheels with friction)
is the optional dynamic model: a skid-steer robot turns by slipping its wheels,
which lets one see how the steering laws cope with a turn rate they only command.
Its contacts use pybullet's pyramid friction (``friction_model``): under the cone
model, pybullet's default, a body that enters a turn at speed can glide straight on
for seconds, wheels turning against each other, with the friction of a sliding
wheel spent sideways instead of against its slip (docs/simulation.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from tauframe.core.types import FloatArray

from .swept import arc_chords


class SkidSteerConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    mass_kg: float = Field(17.0, gt=0.0)
    size_m: tuple[float, float, float] = Field((0.508, 0.430, 0.15), description="chassis")
    wheel_radius_m: float = Field(0.098, gt=0.0)
    track_m: float = Field(0.376, gt=0.0, description="distance between wheel centres")
    track_factor: float = Field(
        1.5,
        ge=1.0,
        description="wheel speeds for u use track_m x this (skid-steer slip; 1.5 like the "
        "Jackal's wheel_separation_multiplier; 2.0 before 2026-12-24, with cone friction)",
    )
    wheelbase_m: float = Field(0.262, gt=0.0)
    max_torque_nm: float = Field(20.0, gt=0.0, description="per wheel")
    friction: float = Field(0.8, ge=0.0, description="wheel-ground lateral friction")
    friction_model: Literal["pyramid", "cone"] = Field(
        "pyramid",
        description="pybullet's contact friction: pyramid (each direction clamped alone) "
        "or cone, pybullet's default, under which the body can glide straight on through "
        "a turn (docs/simulation.md; every skid-steer figure before 2026-12-24)",
    )
    physics_hz: float = Field(240.0, gt=0.0)


class RobotConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    model: Literal["unicycle", "skid_steer"] = "unicycle"
    radius_m: float = Field(0.3, gt=0.0, description="closer to a wall than this: collision")
    start_offset_m: float = Field(0.0, description="start left (+) of the start pose")
    start_yaw_rad: float = Field(0.0, description="start heading relative to the start pose")
    jitter_offset_m: float = Field(0.1, ge=0.0, description="seeded uniform +- start offset")
    jitter_yaw_rad: float = Field(0.05, ge=0.0, description="seeded uniform +- start heading")
    skid_steer: SkidSteerConfig = Field(default_factory=SkidSteerConfig)


def unicycle_step(
    x: float, y: float, th: float, v: float, u: float, dt: float
) -> tuple[float, float, float]:
    """Exact pose after ``dt`` at constant (v, u)."""
    if abs(u) * dt < 1e-9:
        # straight (the arc formula's limit; also avoids dividing by a tiny u)
        c, s = math.cos(th + 0.5 * u * dt), math.sin(th + 0.5 * u * dt)
        return x + v * dt * c, y + v * dt * s, th + u * dt
    th1 = th + u * dt
    r = v / u
    return x + r * (math.sin(th1) - math.sin(th)), y - r * (math.cos(th1) - math.cos(th)), th1


@dataclass
class State:
    """What the platform needs from a robot after a step (world frame)."""

    x: float
    y: float
    yaw: float
    R: FloatArray  # world <- body rotation (3x3)
    z: float  # height of the body origin
    velocity: FloatArray  # of the body origin, world
    omega: FloatArray  # world


class Unicycle:
    kind = "unicycle"

    def __init__(self, x: float, y: float, yaw: float) -> None:
        self.x, self.y, self.yaw = x, y, yaw
        self.v = 0.0
        self.u = 0.0
        #: the last step's swept path, after its start: chords of the arc, end pose last
        self.path: list[tuple[float, float]] = []

    def step(self, v: float, u: float, dt: float) -> None:
        n = arc_chords(v, u, dt)
        x, y, th = self.x, self.y, self.yaw
        self.path = [unicycle_step(x, y, th, v, u, dt * k / n)[:2] for k in range(1, n)]
        self.x, self.y, self.yaw = unicycle_step(x, y, th, v, u, dt)
        self.path.append((self.x, self.y))
        self.v, self.u = v, u

    def state(self) -> State:
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        vel = np.array([self.v * c, self.v * s, 0.0])
        return State(self.x, self.y, self.yaw, R, 0.0, vel, np.array([0.0, 0.0, self.u]))

    def in_contact(self, bodies: list[int]) -> bool:
        """A kinematic robot has no body: the platform's distance test is the contact."""
        return False


class SkidSteer:
    """Four wheels under velocity control; the body's pose comes from the solver."""

    kind = "skid_steer"

    def __init__(
        self, client: Any, cfg: SkidSteerConfig, x: float, y: float, yaw: float, visible: bool
    ) -> None:
        self.p = client
        self.cfg = cfg
        p = client
        lx, ly, lz = cfg.size_m
        r = cfg.wheel_radius_m
        body_col = p.createCollisionShape(p.GEOM_BOX, halfExtents=[lx / 2, ly / 2, lz / 2])
        body_vis = (
            p.createVisualShape(
                p.GEOM_BOX, halfExtents=[lx / 2, ly / 2, lz / 2], rgbaColor=[0.9, 0.7, 0.1, 1]
            )
            if visible
            else -1
        )
        wheel_col = p.createCollisionShape(p.GEOM_CYLINDER, radius=r, height=0.05)
        wheel_vis = (
            p.createVisualShape(
                p.GEOM_CYLINDER, radius=r, length=0.05, rgbaColor=[0.1, 0.1, 0.1, 1]
            )
            if visible
            else -1
        )
        hx, hy = cfg.wheelbase_m / 2, cfg.track_m / 2
        # fl, fr, rl, rr: the links alternate sides. pybullet's solver takes the
        # contacts in link order, and with both left wheels first (fl, rl, fr, rr) the
        # body had a handedness: a right turn in place at 0.5 rad/s got 1.49 rad in
        # 4 s and drifted 0.19 m to the left, a left one 1.97 rad and 0.03 m; on a
        # 0.5 m/s arc, 0.23 against 0.62 rad/s. Alternating, both ways get 2.27 rad
        # and drift under 0.03 m (tests/plugins/platforms/test_sim_robot.py)
        self._wheels = [(hx, hy), (hx, -hy), (-hx, hy), (-hx, -hy)]
        self.z0 = r + 0.005
        roll = p.getQuaternionFromEuler([math.pi / 2, 0, 0])  # cylinder axis along y
        n = len(self._wheels)
        self.body = p.createMultiBody(
            baseMass=cfg.mass_kg,
            baseCollisionShapeIndex=body_col,
            baseVisualShapeIndex=body_vis,
            basePosition=[x, y, self.z0],
            baseOrientation=p.getQuaternionFromEuler([0, 0, yaw]),
            linkMasses=[1.0] * n,
            linkCollisionShapeIndices=[wheel_col] * n,
            linkVisualShapeIndices=[wheel_vis] * n,
            linkPositions=[[wx, wy, 0.0] for wx, wy in self._wheels],
            linkOrientations=[roll] * n,
            linkInertialFramePositions=[[0, 0, 0]] * n,
            linkInertialFrameOrientations=[[0, 0, 0, 1]] * n,
            linkParentIndices=[0] * n,
            linkJointTypes=[p.JOINT_REVOLUTE] * n,
            linkJointAxis=[[0, 0, 1]] * n,  # the wheel's own axis (y of the body)
        )
        for j in range(-1, n):
            p.changeDynamics(self.body, j, lateralFriction=cfg.friction)
        # the client's setting, but only this body has friction contacts (the unicycle
        # is placed, not driven by contacts), so it is the skid-steer's to choose
        p.setPhysicsEngineParameter(enableConeFriction=int(cfg.friction_model == "cone"))
        for j in range(n):
            p.setJointMotorControl2(self.body, j, p.VELOCITY_CONTROL, targetVelocity=0, force=0)
        self.v = 0.0
        self.u = 0.0
        #: the last step's swept path: the body's position after each physics step
        self.path: list[tuple[float, float]] = []

    def step(self, v: float, u: float, dt: float) -> None:
        p, cfg = self.p, self.cfg
        r, half = cfg.wheel_radius_m, cfg.track_factor * cfg.track_m / 2
        # the cylinder axis (+z of the wheel link) points to -y of the body after the
        # roll, so a positive joint speed rolls the wheel backwards: negate
        left = -(v - u * half) / r
        right = -(v + u * half) / r
        targets = [left, right, left, right]  # fl, fr, rl, rr
        p.setJointMotorControlArray(
            self.body,
            list(range(4)),
            p.VELOCITY_CONTROL,
            targetVelocities=targets,
            forces=[cfg.max_torque_nm] * 4,
        )
        n = max(1, round(dt * cfg.physics_hz))
        p.setTimeStep(dt / n)
        self.path = []
        for _ in range(n):
            p.stepSimulation()
            pos = p.getBasePositionAndOrientation(self.body)[0]
            self.path.append((float(pos[0]), float(pos[1])))
        self.v, self.u = v, u

    def state(self) -> State:
        p = self.p
        pos, orn = p.getBasePositionAndOrientation(self.body)
        R = np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
        lin, ang = p.getBaseVelocity(self.body)
        yaw = math.atan2(R[1, 0], R[0, 0])
        return State(
            pos[0], pos[1], yaw, R, pos[2] - self.z0, np.array(lin, float), np.array(ang, float)
        )

    def in_contact(self, bodies: list[int]) -> bool:
        """Whether any part of the robot touches one of ``bodies`` (the walls)."""
        return any(self.p.getContactPoints(bodyA=self.body, bodyB=b) for b in bodies)
