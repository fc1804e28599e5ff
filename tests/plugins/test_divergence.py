"""The centre ROI from the flow's divergence (``rois.estimator: divergence``) through
the tau stages: a frontal plane approached at a known tau with the heading off the
optical axis, rotation and tracking noise; and on the shared real sequences."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from tauframe.plugins.tau.magnitude import MagnitudeConfig, MagnitudeTau

from tauframe.config.settings import RoiStatistics
from tauframe.core.geometry import rotation_matrix
from tauframe.core.roistats import read_rois
from tauframe.core.types import CameraModel, Flow, Roi

CAM = CameraModel(500.0, 500.0, 320.0, 240.0, 640, 480)
DT = 0.1
CENTRE = Roi("c", 260.0, 180.0, 380.0, 300.0)  # 120 px about the principal point


def plane_flow(
    omega: tuple[float, float, float], foe_offset: tuple[float, float], noise_px: float, seed: int
) -> tuple[Flow, float]:
    """A frontal plane 10 m ahead approached at 5 m/s towards the direction imaged at
    PP + ``foe_offset``, the camera rotating at ``omega``: the flow over DT from exact
    projections (plus ``noise_px`` of tracking noise), and the true tau at the
    interval's midpoint ((Z0 + Z1) / 2 v_z)."""
    rng = np.random.default_rng(seed)
    d = np.array([foe_offset[0] / CAM.fx, foe_offset[1] / CAM.fy, 1.0])
    vel = 5.0 * d / np.linalg.norm(d)
    n = 300
    p1 = np.column_stack([rng.uniform(200, 440, n), rng.uniform(120, 360, n)])
    z0 = 10.0  # the plane Z = z0 in camera 0's frame
    R = rotation_matrix(np.array(omega) * DT)
    # camera 1 = camera 0 rotated by R and moved by vel DT: X0 = R X1 + vel DT; the
    # ray of p1 meets the plane where (R X1 + vel DT)_z = z0
    ray = np.column_stack(
        [(p1 - np.array([CAM.cx, CAM.cy])) / np.array([CAM.fx, CAM.fy]), np.ones(n)]
    )
    depth = (z0 - vel[2] * DT) / (ray @ R.T)[:, 2]
    X0 = (ray * depth[:, None]) @ R.T + vel * DT
    p0 = np.column_stack([CAM.fx * X0[:, 0] / X0[:, 2], CAM.fy * X0[:, 1] / X0[:, 2]])
    p0 = p0 + np.array([CAM.cx, CAM.cy])
    p1 = p1 + rng.normal(0, noise_px, p1.shape)
    flow = Flow(np.arange(n), p0, p1, (p1 - p0) / DT, np.ones(n, bool), DT)
    return flow, (z0 + z0 - vel[2] * DT) / 2 / vel[2]


def centre_value(flow: Flow, omega: np.ndarray, derotate: bool, estimator: str) -> float:
    est = MagnitudeTau(MagnitudeConfig(derotate=derotate, form="midpoint"))
    field = est.estimate(flow, CAM, omega)
    stats = RoiStatistics(estimator=estimator, min_count=5)  # type: ignore[arg-type]
    value = read_rois(field, [CENTRE], stats)["c"].value
    assert value is not None
    return value


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_divergence_reads_the_plane_tau_near_an_offset_foe(seed: int) -> None:
    """Heading 25 px off the principal point, 0.3 rad/s of yaw and more, 0.05 px noise:
    derotated, the divergence reads the true tau within 3 %, where the per-feature
    |r| / |dr/dt| from the principal point spreads over an IQR of > 0.3 (the offset
    centre; the trimmed mean happens to average much of it out on a plane)."""
    omega = (0.05, 0.3, 0.1)
    flow, tau = plane_flow(omega, (25.0, -10.0), 0.05, seed)
    w = np.array(omega)
    div = centre_value(flow, w, True, "divergence")
    assert abs(div / tau - 1) < 0.03
    field = MagnitudeTau(MagnitudeConfig(derotate=True, form="midpoint")).estimate(flow, CAM, w)
    q25, q75 = np.percentile(field.tau[CENTRE.contains(field.points)] / tau, [25, 75])
    assert q75 - q25 > 0.3
    # without derotation the divergence near the principal point is still within
    # 10 %: pitch and yaw add 3 (y wx - x wy) / f to it, zero at the centre, where
    # |r| / |dr/dt| is dominated by the rotation's 150 px/s
    raw_div = centre_value(flow, w, False, "divergence")
    raw_stat = centre_value(flow, w, False, "statistic")
    assert abs(raw_div / tau - 1) < 0.10 and abs(raw_stat / tau - 1) > 0.5


def test_divergence_gives_no_value_for_a_rotating_camera_that_does_not_move() -> None:
    """No translation (speed 0): derotated flow is noise, its divergence is about zero;
    half the noise draws give div <= 0 (no value), the rest a tau of tens of seconds."""
    omega = np.array([0.5, -0.8, 0.3])
    values = []
    for seed in range(6):
        flow, _ = plane_flow((0.5, -0.8, 0.3), (0.0, 0.0), 0.05, seed)
        # zero the translation: re-project with the rotation only
        R = rotation_matrix(omega * DT)
        ray = np.column_stack(
            [
                (flow.points - np.array([CAM.cx, CAM.cy])) / np.array([CAM.fx, CAM.fy]),
                np.ones(len(flow)),
            ]
        )
        X0 = ray @ R.T
        p0 = np.column_stack([CAM.fx * X0[:, 0] / X0[:, 2], CAM.fy * X0[:, 1] / X0[:, 2]])
        p0 = p0 + np.array([CAM.cx, CAM.cy])
        p1 = flow.points + np.random.default_rng(seed).normal(0, 0.05, p0.shape)
        still = Flow(flow.ids, p0, p1, (p1 - p0) / DT, flow.valid, DT)
        field = MagnitudeTau(MagnitudeConfig(derotate=True)).estimate(still, CAM, omega)
        stats = RoiStatistics(estimator="divergence", min_count=5)
        values.append(read_rois(field, [CENTRE], stats)["c"].value)
    assert all(v is None or v > 20.0 for v in values)


# --- the shared real sequences ---------------------------------------------------


def kitti_report(path: Path, *sets: str, camera: str | None = None) -> dict[str, Any]:
    from tauframe.analysis.evaltau import evaluate, perception_config
    from tauframe.analysis.groundtruth import load_sequence
    from tauframe.extend.manager import load_registry

    registry = load_registry()
    # replay_kitti.yaml's tracker and ROIs, the centre pinned to the principal point
    # (and the derotation and time of the figures below: linear, the flow's interval)
    pinned = [
        "tau.centre=principal_point",
        "tau.foe.source=flow",
        "tau.derotation=linear",
        "tau.at=interval",
        *sets,
    ]
    config = perception_config("configs/replay_kitti.yaml", pinned, path, registry)
    seq = load_sequence(path, camera, 0.573 if camera else None)
    return evaluate(seq, config, registry)


@pytest.mark.data
def test_divergence_on_kitti_forward_reads_low_against_the_disparity_truth(
    shared_data: Path,
) -> None:
    """What docs/perception.md reports: on the straight KITTI excerpt the centre ROI's
    divergence reads 0.77x the disparity truth on every frame (its flow is 0.5-1.3 px
    per frame, the region sits above the FOE, and div adds (p - p_foe) . grad(1/tau));
    the trimmed mean of per-feature taus reads 0.85x, 0.90x about the FOE."""
    path = shared_data / "kitti_forward_ch8"
    camera = "718.856,718.856,607.1928,185.2157"
    div = kitti_report(path, "rois.estimator=divergence", "rois.estimator_rois=[c]", camera=camera)
    base = kitti_report(path, camera=camera)
    foe = kitti_report(path, "tau.centre=foe", camera=camera)
    c_div, c_base = div["per_roi"]["c"], base["per_roi"]["c"]
    assert c_div["value_frames"] == 5 and 0.70 <= c_div["value_ratio"] <= 0.85
    assert 0.80 <= c_base["value_ratio"] < foe["per_roi"]["c"]["value_ratio"] - 0.03
    # the other ROIs keep the statistic
    assert div["per_roi"]["r"]["value_ratio"] == base["per_roi"]["r"]["value_ratio"]


@pytest.mark.data
def test_divergence_on_the_tum_rotation_reads_no_approach(shared_data: Path) -> None:
    """The rotation-only TUM excerpt with configs/replay_tum.yaml: divergence in every ROI
    reads no approach in >= 95 % of the readings (the statistic: 94 %)."""
    from tauframe.analysis.evaldepth import evaluate_recording
    from tauframe.analysis.evaltau import perception_config
    from tauframe.extend.manager import load_registry

    path = shared_data / "tum_fr1_rpy_f600-659"
    registry = load_registry()
    found = {}
    for sets in ([], ["rois.estimator=divergence"]):
        config = perception_config("configs/replay_tum.yaml", sets, path, registry)
        found[bool(sets)] = evaluate_recording(path, config, registry, None, None)["no_approach"]
    assert found[True] >= 0.95 and found[True] > found[False] >= 0.90
