"""Pinhole geometry: rotational flow, rotations, poses, triangulation, flow terms."""

from __future__ import annotations

import numpy as np
import pytest

from tauframe.core.geometry import (
    angular_velocity,
    backproject,
    centre_point,
    flow_terms,
    forward_speed,
    project,
    rotation_matrix,
    rotation_vector,
    rotational_flow,
    to_camera,
    triangulate,
)
from tauframe.core.types import CameraModel, Flow

CAM = CameraModel(500.0, 480.0, 330.0, 235.0, 640, 480)


def pose(rvec: list[float], centre: list[float]) -> np.ndarray:
    return np.hstack([rotation_matrix(np.array(rvec)), np.array(centre)[:, None]])


def scene_points(n: int = 200, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.stack([rng.uniform(-4, 4, n), rng.uniform(-3, 3, n), rng.uniform(4, 30, n)], axis=1)


def test_rotational_flow_matches_projected_rotation() -> None:
    """A tiny rotation moves each pixel by rotational_flow * dt, whatever its depth."""
    X = scene_points()
    omega = np.array([0.2, -0.5, 0.3])
    dt = 1e-5
    p0 = project(X, CAM)
    # dP/dt = -omega x P: the camera rotates by omega, static points counter-rotate
    p1 = project(X @ rotation_matrix(-omega * dt).T, CAM)
    np.testing.assert_allclose((p1 - p0) / dt, rotational_flow(p0, CAM, omega), rtol=1e-3)


def test_rotation_vector_inverts_rotation_matrix() -> None:
    for rvec in ([0.1, -0.2, 0.3], [1e-12, 0.0, 0.0], [0.0, 2.5, 0.0]):
        v = np.array(rvec)
        np.testing.assert_allclose(rotation_vector(rotation_matrix(v)), v, atol=1e-12)


def test_angular_velocity_and_forward_speed_from_poses() -> None:
    """KITTI poses are camera->world; the rates are in the later camera's frame."""
    omega = np.array([0.01, -0.4, 0.02])
    dt = 0.1
    a = pose([0.0, 0.3, 0.0], [1.0, 0.0, 2.0])
    Rb = a[:, :3] @ rotation_matrix(omega * dt)
    Cb = a[:, 3] + Rb @ np.array([0.0, 0.0, 0.8])  # 0.8 m along b's optical axis
    b = np.hstack([Rb, Cb[:, None]])
    np.testing.assert_allclose(angular_velocity(a, b, dt), omega, atol=1e-12)
    assert forward_speed(a, b, dt) == pytest.approx(8.0)


def test_to_camera_and_backproject_invert_projection() -> None:
    X = scene_points()
    p = pose([0.05, -0.1, 0.02], [0.5, -0.2, 1.0])
    Xc = to_camera(X, p)
    back = backproject(project(Xc, CAM), Xc[:, 2], CAM)
    np.testing.assert_allclose(back, Xc, atol=1e-9)


@pytest.mark.parametrize("views", [2, 5])
def test_triangulate_recovers_points(views: int) -> None:
    X = scene_points(50)
    poses = [pose([0.0, -0.04 * i, 0.0], [0.05 * i, 0.0, 1.0 * i]) for i in range(views)]
    pts = np.stack([project(to_camera(X, p), CAM) for p in poses], axis=1)
    P = np.broadcast_to(np.stack(poses), (len(X), views, 3, 4))
    np.testing.assert_allclose(triangulate(pts, P, CAM), X, rtol=1e-6)


def test_triangulate_of_no_features_is_empty() -> None:
    assert triangulate(np.zeros((0, 2, 2)), np.zeros((0, 2, 3, 4)), CAM).shape == (0, 3)


def test_centre_point_principal_point_or_image_centre() -> None:
    np.testing.assert_array_equal(centre_point(CAM, "principal_point"), [330.0, 235.0])
    np.testing.assert_array_equal(centre_point(CAM, "image_centre"), [320.0, 240.0])


def test_flow_terms_forms_and_derotation_at_the_midpoint() -> None:
    p0 = np.array([[400.0, 300.0], [100.0, 50.0]])
    p1 = np.array([[410.0, 306.0], [90.0, 44.0]])
    dt = 0.1
    flow = Flow(np.arange(2), p0, p1, (p1 - p0) / dt, np.ones(2, bool), dt)
    c = centre_point(CAM, "principal_point")
    r, v = flow_terms(flow, CAM, "principal_point", "forward", None)
    np.testing.assert_array_equal(r, p1 - c)
    np.testing.assert_array_equal(v, (p1 - p0) / dt)
    omega = np.array([0.0, 0.3, 0.0])
    r, v = flow_terms(flow, CAM, "principal_point", "midpoint", omega)
    mid = (p0 + p1) / 2
    np.testing.assert_array_equal(r, mid - c)
    np.testing.assert_allclose(v, (p1 - p0) / dt - rotational_flow(mid, CAM, omega))
