"""The pybullet camera: intrinsics against the rendered image, metric depth, angular
velocity convention, renderer selection and its fallback."""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from tauframe.plugins.platforms.pybullet_sim import camera as cam
from tauframe.plugins.platforms.pybullet_sim.renderer import Connection, connect
from tauframe.plugins.platforms.pybullet_sim.scene import Scene
from tauframe.plugins.platforms.pybullet_sim.textures import TextureConfig
from tauframe.plugins.platforms.pybullet_sim.worlds import Wall, World

from tauframe.core.geometry import rotational_flow
from tauframe.errors import UserError

pytestmark = pytest.mark.sim
CFG = cam.CameraConfig(width=320, height=240, hfov_rad=1.518, forward_m=0.0, height_m=0.5)


def _egl_or_skip() -> None:
    conn = connect("auto", False)
    conn.close()
    if conn.renderer != "egl":
        pytest.skip(f"EGL does not load here: {conn.note}")


@pytest.fixture(params=["tiny", "egl"])
def renderer(request: pytest.FixtureRequest) -> Iterator[Connection]:
    if request.param == "egl":
        _egl_or_skip()
    conn = connect(request.param, False)
    yield conn
    conn.close()


def _render(conn: Connection, scene: Scene, R: Any, eye: Any) -> tuple[Any, Any, Any]:
    k = cam.intrinsics(CFG)
    which = "egl" if conn.renderer == "egl" else "tiny"
    proj = cam.projection_matrix(k, CFG.near_m, CFG.far_m, which)
    return scene.render(k.width, k.height, cam.view_matrix(R, eye), proj, conn.render_flag, True)


def test_camera_projection_matrix_is_the_camera_model() -> None:
    """Clip -> NDC -> window -> OpenCV pixel through our GL matrix equals fx X/Z + cx,
    and its focal terms equal pybullet's own matrix for the *vertical* fov."""
    import pybullet

    k = cam.intrinsics(CFG)
    rng = np.random.default_rng(0)
    pts = np.c_[rng.uniform(-2, 2, 50), rng.uniform(-1, 1, 50), rng.uniform(0.5, 20, 50)]
    P = np.array(cam.projection_matrix(k, 0.05, 100.0, "egl")).reshape(4, 4).T
    eye_gl = np.c_[pts[:, 0], -pts[:, 1], -pts[:, 2], np.ones(50)]  # camera -> GL eye
    clip = eye_gl @ P.T
    ndc = clip[:, :3] / clip[:, 3:]
    u = (ndc[:, 0] + 1) * k.width / 2 - 0.5
    v = k.height - (ndc[:, 1] + 1) * k.height / 2 - 0.5
    assert np.allclose(u, k.fx * pts[:, 0] / pts[:, 2] + k.cx, atol=1e-9)
    assert np.allclose(v, k.fy * pts[:, 1] / pts[:, 2] + k.cy, atol=1e-9)
    vfov = 2 * math.atan(k.height / 2 / k.fy)
    ref = np.array(pybullet.computeProjectionMatrixFOV(math.degrees(vfov), 320 / 240, 0.05, 100.0))
    ref = ref.reshape(4, 4).T
    assert P[0, 0] == pytest.approx(ref[0, 0], rel=1e-6)
    assert P[1, 1] == pytest.approx(ref[1, 1], rel=1e-6)
    assert np.allclose(P[2:, 2:], ref[2:, 2:], rtol=1e-5)
    d = (ndc[:, 2] + 1) / 2  # the depth buffer value
    assert np.allclose(cam.linear_depth(d, 0.05, 100.0), pts[:, 2], rtol=1e-9)


def test_camera_markers_render_where_the_camera_model_projects_them(
    renderer: Connection, tmp_path: Path
) -> None:
    p = renderer.client
    world = World("test", (), (0.0, 0.0, 0.0), ((9.0, -1.0), (9.0, 1.0)))
    scene = Scene(p, world, TextureConfig(), 0, tmp_path, "uv")
    targets = [(3.0, 0.0, 0.5), (3.0, 0.7, 0.9), (4.0, -1.1, 0.1), (2.5, 0.33, 0.61)]
    bodies = []
    for t in targets:
        vis = p.createVisualShape(p.GEOM_BOX, halfExtents=[0.01, 0.1, 0.1], rgbaColor=[0, 0, 0, 1])
        bodies.append(p.createMultiBody(0, -1, vis, list(t)))
    R, eye = cam.camera_pose(CFG, 0.0, 0.0, 0.0)
    _, _, seg = _render(renderer, scene, R, eye)
    k = cam.intrinsics(CFG)
    for body, (x, y, z) in zip(bodies, targets, strict=True):
        ys, xs = np.nonzero(seg == body)
        face = np.array([[x - 0.01, y, z]])  # the face the camera sees
        u, v, depth = cam.project(k, R, eye, face)[0]
        assert depth == pytest.approx(x - 0.01)
        # a centroid of whole pixels: within 0.4 px of the projected centre (a half-pixel
        # convention error would show as 0.5 px in every marker)
        assert abs(xs.mean() - u) < 0.4 and abs(ys.mean() - v) < 0.4, (body, u, v)


def test_camera_depth_buffer_gives_metric_depth(renderer: Connection, tmp_path: Path) -> None:
    """A wall 3 m ahead, facing the camera, and one along the side: every pixel's Z
    is the ray's intersection with the wall's face."""
    p = renderer.client
    ahead = Wall((3.05, -3.0), (3.05, 3.0), 0.1, 2.5, 1)  # face at x = 3.0
    side = Wall((-1.0, 1.55), (2.9, 1.55), 0.1, 2.5, -1)  # face at y = 1.5
    world = World("test", (ahead, side), (0.0, 0.0, 0.0), ((9.0, -1.0), (9.0, 1.0)))
    scene = Scene(p, world, TextureConfig(), 0, tmp_path, "uv")
    R, eye = cam.camera_pose(CFG, 0.0, 0.0, 0.0)
    _, buf, seg = _render(renderer, scene, R, eye)
    z = cam.linear_depth(buf, CFG.near_m, CFG.far_m)
    k = cam.intrinsics(CFG)
    on_ahead = seg == scene.wall_bodies[0]
    assert on_ahead.sum() > 1000
    assert np.median(np.abs(z[on_ahead] - 3.0)) < 2e-3
    on_side = seg == scene.wall_bodies[1]
    _, us = np.nonzero(on_side)
    left = (k.cx - us) / k.fx  # the ray's leftward component per metre of Z
    expect = 1.5 / left  # Z where the ray meets y = 1.5
    assert on_side.sum() > 1000
    assert np.median(np.abs(z[on_side] / expect - 1)) < 2e-3
    assert np.isinf(z[seg == -1]).all()  # background: no depth, so no true tau


def test_camera_angular_velocity_convention() -> None:
    """A left turn (u > 0) about world z-up is omega = (0, -u, 0) in camera x right,
    y down, z forward; the world then flows to the right of the image."""
    u = 0.4
    assert np.allclose(cam.omega_camera(u, 0.0), [0.0, -u, 0.0])
    R = cam.camera_rotation(0.3, 0.2)
    assert np.allclose(cam.omega_camera(u, 0.2), R.T @ np.array([0.0, 0.0, u]))
    assert np.allclose(R.T @ R, np.eye(3)) and np.linalg.det(R) == pytest.approx(1.0)
    k = cam.intrinsics(CFG)
    flow = rotational_flow(np.array([[160.0, 120.0]]), k, cam.omega_camera(u, 0.0))
    assert flow[0, 0] == pytest.approx(u * k.fx) and flow[0, 1] == pytest.approx(0.0)


def test_camera_egl_falls_back_to_tiny_renderer(tmp_path: Path) -> None:
    missing = str(tmp_path / "eglRenderer.so")
    conn = connect("auto", False, library=missing)
    try:
        assert conn.renderer == "tiny"
        assert "EGL plugin not found" in conn.note
        assert conn.render_flag == conn.client.ER_TINY_RENDERER
    finally:
        conn.close()
    with pytest.raises(UserError, match=r"platform.renderer: egl requested but EGL plugin not"):
        connect("egl", False, library=missing)
    tiny = connect("tiny", False)
    assert tiny.renderer == "tiny" and tiny.note == "TinyRenderer (requested)"
    tiny.close()


def test_camera_gui_without_a_display_is_a_user_error(monkeypatch: pytest.MonkeyPatch) -> None:
    """pybullet itself would end the process when it cannot open its window."""
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(UserError, match=r"platform.gui: no display"):
        connect("auto", True)


def test_camera_projective_texturing_draws_the_uv_walls(tmp_path: Path) -> None:
    """EGL's fast projective mode and its UV mode show the same wall pattern."""
    _egl_or_skip()
    from tauframe.plugins.platforms.pybullet_sim.worlds import WorldConfig, build_world

    world = build_world(WorldConfig(kind="L", segments_m=[6.0, 5.0]))
    images = []
    for texturing in ("uv", "projective"):
        conn = connect("egl", False)
        try:
            scene = Scene(conn.client, world, TextureConfig(), 4, tmp_path, texturing)  # type: ignore[arg-type]
            assert scene.texturing == texturing
            R, eye = cam.camera_pose(CFG, 1.0, 0.3, 0.2)
            images.append(_render(conn, scene, R, eye)[0].astype(float))
        finally:
            conn.close()
    a, b = images
    # the two shaders light walls slightly differently: compare the pattern, not levels
    hp = [x - _blur(x) for x in (a, b)]
    ncc = float(np.corrcoef(hp[0].ravel(), hp[1].ravel())[0, 1])
    assert ncc > 0.85, ncc


def _blur(img: Any) -> Any:
    import cv2

    return cv2.GaussianBlur(img, (0, 0), 4.0)
