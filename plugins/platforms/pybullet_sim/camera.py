"""The forward camera: mounting, view and projection matrices, depth linearisation.

The projection matrix is built from the same intrinsics tauframe uses,
:meth:`CameraModel.from_hfov`, rather than from pybullet's
``computeProjectionMatrixFOV``, so the pinhole model that perception assumes is
exactly the one the renderer draws with (pybullet's ``fov`` is the vertical one,
an easy source of a wrong focal length). OpenCV puts pixel centres at integer
coordinates while OpenGL puts them at half-integers; the principal-point terms of
the matrix absorb that offset (per renderer: TinyRenderer samples at pixel
corners), so a point projected with the CameraModel lands on the pixel it is drawn
in, to a fraction of a pixel (tests/test_sim_camera.py measures it).
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationInfo, field_validator

from tauframe.core.types import CameraModel, FloatArray

from .pan import PanConfig

#: where each renderer samples pixel (i, j) in window coordinates measured from the
#: top-left image corner, minus (i, j): OpenGL samples pixel centres; TinyRenderer
#: samples integer coordinates of its bottom-up window, i.e. the left/bottom corner
PIXEL_SAMPLE_OFFSET = {"egl": (0.5, 0.5), "tiny": (0.0, 1.0)}


class CameraConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    width: int = Field(320, ge=16, le=4096)
    height: int = Field(240, ge=16, le=4096)
    hfov_rad: float = Field(1.518, gt=0.05, lt=3.0, description="horizontal field of view")
    fps: float = Field(30.0, gt=0.0, le=1000.0, description="frames per second of sim time")
    height_m: float = Field(0.4, gt=0.0, description="lens above the floor")
    forward_m: float = Field(0.25, description="lens ahead of the robot's turning centre")
    pitch_rad: float = Field(0.0, ge=-1.0, le=1.0, description="tilt, positive = down")
    noise_std: float = Field(0.0, ge=0.0, description="Gaussian image noise, grey levels")
    near_m: float = Field(0.05, gt=0.0)
    far_m: float = Field(100.0, gt=0.0)
    pan: PanConfig = Field(default_factory=PanConfig, description="a pan joint (docs/gaze.md)")

    @field_validator("far_m")
    @classmethod
    def _beyond_near(cls, far: float, info: ValidationInfo) -> float:
        """near >= far inverts the depth buffer: every true depth (and tau) is wrong."""
        near = info.data.get("near_m")
        if near is not None and far <= near:
            raise ValueError(f"must be greater than near_m ({near:g})")
        return far


def intrinsics(cfg: CameraConfig) -> CameraModel:
    return CameraModel.from_hfov(cfg.width, cfg.height, cfg.hfov_rad)


def camera_rotation(yaw: float, pitch: float) -> FloatArray:
    """World <- camera rotation; columns are the camera's x (right), y (down), z
    (forward) axes in the world (x, y on the floor, z up)."""
    c, s = math.cos(yaw), math.sin(yaw)
    fwd = np.array([c, s, 0.0])
    right = np.array([s, -c, 0.0])
    up = np.array([0.0, 0.0, 1.0])
    z = math.cos(pitch) * fwd - math.sin(pitch) * up
    y = np.cross(z, right)
    return np.stack([right, y, z], axis=1)


def pan_rotation(angle: float) -> FloatArray:
    """Body <- pan-head rotation: ``angle`` about the body's z (up), left positive."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def camera_pose(
    cfg: CameraConfig, x: float, y: float, yaw: float, z0: float = 0.0
) -> tuple[FloatArray, FloatArray]:
    """(R world<-camera, lens position) for a robot at (x, y, yaw)."""
    R = camera_rotation(yaw, cfg.pitch_rad)
    fwd = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    eye = np.array([x, y, z0 + cfg.height_m]) + cfg.forward_m * fwd
    return R, eye


def omega_camera(yaw_rate: float, pitch: float) -> FloatArray:
    """Camera-frame angular velocity of a yaw rate about world z (up).

    World z is (0, -cos p, -sin p) in camera coordinates, so a left turn (u > 0)
    of an unpitched camera is a rotation about -y (y points down).
    """
    return np.array([0.0, -yaw_rate * math.cos(pitch), -yaw_rate * math.sin(pitch)])


def view_matrix(R: FloatArray, eye: FloatArray) -> list[float]:
    """OpenGL view matrix (column-major, as pybullet takes it). The GL eye frame is
    the camera frame with y and z negated (y up, looking down -z)."""
    R_gl = R @ np.diag([1.0, -1.0, -1.0])
    V = np.eye(4)
    V[:3, :3] = R_gl.T
    V[:3, 3] = -R_gl.T @ eye
    out: list[float] = V.T.reshape(-1).tolist()
    return out


def projection_matrix(cam: CameraModel, near: float, far: float, renderer: str) -> list[float]:
    """OpenGL projection (column-major) whose pixels follow ``cam`` in OpenCV convention."""
    w, h = cam.width, cam.height
    sx, sy = PIXEL_SAMPLE_OFFSET[renderer]
    P = np.zeros((4, 4))
    P[0, 0] = 2.0 * cam.fx / w
    P[1, 1] = 2.0 * cam.fy / h
    # x_ndc = 2 (u + s) / w - 1 with u = fx X/Z + cx; likewise y, counted from the top
    P[0, 2] = -(2.0 * (cam.cx + sx) / w - 1.0)
    P[1, 2] = 2.0 * (cam.cy + sy) / h - 1.0
    P[2, 2] = -(far + near) / (far - near)
    P[2, 3] = -2.0 * far * near / (far - near)
    P[3, 2] = -1.0
    out: list[float] = P.T.reshape(-1).tolist()
    return out


def linear_depth(buffer: FloatArray, near: float, far: float) -> FloatArray:
    """Metric Z along the optical axis from the [0, 1] depth buffer; inf where nothing
    was drawn (the background), so no feature there gets a finite true tau."""
    d = np.asarray(buffer, dtype=np.float64)
    z: FloatArray = far * near / (far - (far - near) * d)
    z[d >= 1.0 - 1e-7] = np.inf
    return z


def project(cam: CameraModel, R: FloatArray, eye: FloatArray, points: FloatArray) -> FloatArray:
    """Pixel coordinates (N, 2) and depth of world points: the CameraModel's pinhole."""
    pc = (points - eye) @ R  # world -> camera: R^T (p - eye), row-wise
    u = cam.fx * pc[:, 0] / pc[:, 2] + cam.cx
    v = cam.fy * pc[:, 1] / pc[:, 2] + cam.cy
    out: FloatArray = np.stack([u, v, pc[:, 2]], axis=1)
    return out
