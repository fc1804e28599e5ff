"""Pinhole-camera geometry shared by tau estimators and ground truth.

Conventions: camera coordinates x right, y down, z forward; a *pose* is a 3x4
camera->world matrix [R | C] (KITTI's ``poses.txt``), so a world point X is at
R^T (X - C) in the camera and the camera's centre is C.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from tauframe.core.types import CameraModel, FloatArray, Flow

Centre = Literal["principal_point", "image_centre"]
Form = Literal["forward", "midpoint"]


def rotational_flow(points: FloatArray, camera: CameraModel, omega: FloatArray) -> FloatArray:
    """Image velocity (px/s) that a pure rotation ``omega`` (rad/s, camera frame: x right,
    y down, z forward) induces at ``points``, independent of depth.

    From dP/dt = -omega x P for a static point P and x = X/Z, y = Y/Z:
    xdot = wx*x*y - wy*(1 + x^2) + wz*y,  ydot = wx*(1 + y^2) - wy*x*y - wz*x.
    Subtracting it leaves the translational flow, whose tau is the time-to-transit.
    """
    wx, wy, wz = (float(w) for w in omega)
    x = (points[:, 0] - camera.cx) / camera.fx
    y = (points[:, 1] - camera.cy) / camera.fy
    xdot = wx * x * y - wy * (1.0 + x * x) + wz * y
    ydot = wx * (1.0 + y * y) - wy * x * y - wz * x
    flow: FloatArray = np.stack([xdot * camera.fx, ydot * camera.fy], axis=1)
    return flow


def centre_point(camera: CameraModel, which: Centre) -> FloatArray:
    """Where r is measured from. The focus of expansion of a camera translating along
    its optical axis is the principal point; the paper (and its code) used the image
    centre, which is the same point in a simulator but ~13 px off on KITTI."""
    if which == "image_centre":
        return np.array([camera.width / 2.0, camera.height / 2.0])
    return np.array([camera.cx, camera.cy])


def flow_terms(
    flow: Flow,
    camera: CameraModel,
    centre: Centre,
    form: Form,
    omega: FloatArray | None,
    exact: bool = False,
) -> tuple[FloatArray, FloatArray]:
    """The position r (from the centre) and the translational image velocity v of each
    feature, the two ingredients of every tau.

    With ``omega`` the depth-free rotational flow (:func:`rotational_flow`) is
    subtracted, evaluated at the interval's midpoint (at p1 instead the derotated tau
    on kitti_turn_seq is ~11 % high instead of ~3 %), and p0' = p0. With ``exact`` the
    rotation is undone exactly instead (:func:`rotated_into_current`): the previous
    position's ray is turned by the interval's rotation exp([omega dt]) into the
    current frame's orientation, p0', so v = (p1 - p0') / dt is the translational
    displacement in the current frame's coordinates, radiating from the image of the
    current frame's velocity. The two agree to second order; at KITTI's 2.5 deg per
    frame the linear one leaves 1-3 % of tau at the image's sides (noise-free flows
    from the poses: fl 1.034x, fr 1.012x forward; exact and ``at: frame``: 1.000x;
    tests/plugins/test_tau_lag.py). ``form`` picks where r is taken:

    - ``forward``: r = p1 - c (the paper). For motion along the axis r ~ 1/Z, so
      r1 dt / (r1 - r0) = Z0 / v: the tau of the *previous* frame, one frame (dt) high.
    - ``midpoint``: r = (p0' + p1) / 2 - c gives (Z0 + Z1) / (2 v), the exact tau at
      the interval's midpoint time, i.e. half a frame (dt / 2) above the current
      frame's.

    (a tau stage's ``at: frame`` removes that lag.) With ``omega`` None (unknown) the
    flow is used as measured.
    """
    c = centre_point(camera, centre)
    p0, v = flow.points0, flow.velocities
    if omega is not None and len(flow) and exact and flow.dt > 0:
        p0 = rotated_into_current(flow.points0, camera, omega * flow.dt)
        v = (flow.points - p0) / flow.dt
    elif omega is not None and len(flow):
        v = v - rotational_flow((flow.points0 + flow.points) / 2.0, camera, omega)
    r = ((p0 + flow.points) / 2.0 if form == "midpoint" else flow.points) - c
    return r, v


def rotated_into_current(points: FloatArray, camera: CameraModel, rvec: FloatArray) -> FloatArray:
    """Where the previous frame's pixels would be seen had the camera only rotated by
    ``rvec`` (axis-angle, the previous camera's coordinates; omega dt of
    :func:`angular_velocity`): each ray d becomes R^T d with R = exp([rvec])."""
    R = rotation_matrix(np.asarray(rvec, dtype=float))
    rays = backproject(points, np.ones(len(points)), camera)
    return project(rays @ R, camera)  # row-wise R^T d


def rotation_vector(R: FloatArray) -> FloatArray:
    """Axis-angle vector of a rotation matrix (the log map), robust near zero."""
    cos = np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)
    angle = float(np.arccos(cos))
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if angle < 1e-9:
        small: FloatArray = w / 2.0
        return small
    vec: FloatArray = w * (angle / (2.0 * np.sin(angle)))
    return vec


def rotation_matrix(rvec: FloatArray) -> FloatArray:
    """Rodrigues: rotation matrix of an axis-angle vector."""
    theta = float(np.linalg.norm(rvec))
    if theta < 1e-12:
        return np.eye(3)
    k = rvec / theta
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    R: FloatArray = np.eye(3) + np.sin(theta) * K + (1 - np.cos(theta)) * (K @ K)
    return R


def angular_velocity(pose_a: FloatArray, pose_b: FloatArray, dt: float) -> FloatArray:
    """Mean angular velocity (rad/s, camera frame) from pose a to pose b: the rotation
    taking camera-b coordinates to camera-a coordinates is R_a^T R_b = exp([omega dt])."""
    w: FloatArray = rotation_vector(pose_a[:, :3].T @ pose_b[:, :3]) / dt
    return w


def forward_speed(pose_a: FloatArray, pose_b: FloatArray, dt: float) -> float:
    """Speed along pose b's optical axis over the interval (m/s), the v of tau = Z / v."""
    return float((pose_b[:, :3].T @ (pose_b[:, 3] - pose_a[:, 3]))[2] / dt)


def velocity(pose_a: FloatArray, pose_b: FloatArray, dt: float) -> FloatArray:
    """Mean translational velocity (m/s) from pose a to pose b in pose b's camera
    coordinates; its z component is :func:`forward_speed`."""
    v: FloatArray = pose_b[:, :3].T @ (pose_b[:, 3] - pose_a[:, 3]) / dt
    return v


def image_of_direction(direction: FloatArray, camera: CameraModel) -> FloatArray | None:
    """The pixel a camera-frame direction points at (the focus of expansion of a
    camera moving along it); None when it does not point forward (z <= 0)."""
    x, y, z = (float(c) for c in direction)
    if not z > 0:
        return None
    return np.array([camera.fx * x / z + camera.cx, camera.fy * y / z + camera.cy])


def to_camera(X: FloatArray, pose: FloatArray) -> FloatArray:
    """World points (N, 3) in the coordinates of the camera at ``pose``."""
    Xc: FloatArray = (X - pose[:, 3]) @ pose[:, :3]
    return Xc


def project(Xc: FloatArray, camera: CameraModel) -> FloatArray:
    """Pixels of camera-frame points (N, 3); points behind the camera give nonsense,
    so callers check Z > 0."""
    with np.errstate(divide="ignore", invalid="ignore"):
        u = camera.fx * Xc[:, 0] / Xc[:, 2] + camera.cx
        v = camera.fy * Xc[:, 1] / Xc[:, 2] + camera.cy
    out: FloatArray = np.stack([u, v], axis=1)
    return out


def backproject(points: FloatArray, depth: FloatArray, camera: CameraModel) -> FloatArray:
    """Camera-frame points of pixels with depth Z along the optical axis."""
    x = (points[:, 0] - camera.cx) / camera.fx
    y = (points[:, 1] - camera.cy) / camera.fy
    out: FloatArray = np.stack([x * depth, y * depth, depth], axis=1)
    return out


def triangulate(points: FloatArray, poses: FloatArray, camera: CameraModel) -> FloatArray:
    """World points of N features each seen in m >= 2 views (linear DLT, batched).

    ``points`` is (N, m, 2) pixels, ``poses`` (N, m, 3, 4) camera->world. Each view
    contributes x P3 - P1 and y P3 - P2 with P = [R^T | -R^T C] in normalised image
    coordinates (which conditions the system); the solution is the right singular
    vector of the smallest singular value. This is what cv2.triangulatePoints does
    for two views, for any number of views and many features at once.
    """
    if points.shape[0] == 0:
        return np.zeros((0, 3))
    R = poses[..., :3]
    C = poses[..., 3]
    Rt = np.swapaxes(R, -1, -2)
    P = np.concatenate([Rt, -(Rt @ C[..., None])], axis=-1)  # (N, m, 3, 4)
    x = (points[..., 0] - camera.cx) / camera.fx
    y = (points[..., 1] - camera.cy) / camera.fy
    rows_x = x[..., None] * P[..., 2, :] - P[..., 0, :]
    rows_y = y[..., None] * P[..., 2, :] - P[..., 1, :]
    A = np.concatenate([rows_x, rows_y], axis=1)  # (N, 2m, 4)
    _, _, vt = np.linalg.svd(A)
    h = vt[:, -1, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        X: FloatArray = h[:, :3] / h[:, 3:4]
    return X
