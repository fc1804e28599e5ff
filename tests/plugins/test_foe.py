"""Focus-of-expansion estimation (``centre: foe``): synthetic flows with known FOE
offsets, noise, outliers and no translation; the tau it gives; and the real KITTI
turn, against the FOE of the poses' translation."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from tauframe.plugins.tau.foe import FoeCentre, FoeSettings, estimate_foe
from tauframe.plugins.tau.magnitude import MagnitudeConfig, MagnitudeTau
from tauframe.plugins.tau.radial import RadialConfig, RadialTau

from tauframe.core.geometry import rotation_matrix, rotational_flow
from tauframe.core.types import CameraModel, Flow

CAM = CameraModel(500.0, 500.0, 320.0, 240.0, 640, 480)
PP = np.array([CAM.cx, CAM.cy])
DT = 0.1


def scene_flow(
    foe_offset: tuple[float, float],
    speed: float = 5.0,
    omega: tuple[float, float, float] = (0.0, 0.0, 0.0),
    n: int = 400,
    noise_px: float = 0.0,
    outliers: float = 0.0,
    seed: int = 0,
) -> tuple[Flow, np.ndarray]:
    """Static points 4-40 m ahead seen by a camera translating towards the direction
    whose image is PP + ``foe_offset`` (``speed`` m/s along it, a car at 18 km/h) and rotating at
    ``omega``; flow over DT from the exact projections. Returns the flow and each
    feature's true tau at the interval's midpoint ((Z0 + Z1) / 2 v_z)."""
    rng = np.random.default_rng(seed)
    d = np.array([foe_offset[0] / CAM.fx, foe_offset[1] / CAM.fy, 1.0])
    vel = speed * d / np.linalg.norm(d)
    p1 = np.column_stack([rng.uniform(20, 620, n), rng.uniform(20, 460, n)])
    Z1 = rng.uniform(4.0, 40.0, n)
    X1 = np.column_stack([(p1[:, 0] - CAM.cx) / CAM.fx * Z1, (p1[:, 1] - CAM.cy) / CAM.fy * Z1, Z1])
    # camera 0 is the world; camera 1 is rotated by exp(omega DT) and moved by vel DT
    R = rotation_matrix(np.array(omega) * DT)
    X0 = X1 @ R.T + vel * DT
    p0 = np.column_stack(
        [CAM.fx * X0[:, 0] / X0[:, 2] + CAM.cx, CAM.fy * X0[:, 1] / X0[:, 2] + CAM.cy]
    )
    p1 = p1 + rng.normal(0, noise_px, p1.shape)
    bad = rng.random(n) < outliers  # moving objects: flow in random directions
    p1[bad] = p0[bad] + rng.normal(0, 8.0, (int(bad.sum()), 2))
    v = (p1 - p0) / DT
    flow = Flow(np.arange(n), p0, p1, v, np.ones(n, bool), DT)
    with np.errstate(divide="ignore"):  # speed 0: no true tau
        return flow, (X0[:, 2] + Z1) / 2 / vel[2]


def derotated(flow: Flow, omega: tuple[float, float, float]) -> np.ndarray:
    mid = (flow.points0 + flow.points) / 2
    v: np.ndarray = flow.velocities - rotational_flow(mid, CAM, np.array(omega))
    return v


@pytest.mark.parametrize("offset", [(0.0, 0.0), (40.0, -20.0), (-90.0, 35.0), (150.0, 60.0)])
def test_foe_found_at_known_offsets_with_noise_and_outliers(offset: tuple[float, float]) -> None:
    omega = (0.02, -0.15, 0.05)  # about 1 degree per frame
    flow, _ = scene_flow(offset, omega=omega, noise_px=0.1, outliers=0.2)
    s = FoeSettings(prior_px=1000.0)  # a weak prior: the data decide
    mid = (flow.points0 + flow.points) / 2
    foe, found = estimate_foe(mid, derotated(flow, omega), PP, s, DT, CAM.width)
    assert found
    # the heading seen from the camera at the interval's middle, half a rotation on
    d = rotation_matrix(np.array(omega) * DT / 2).T @ [offset[0] / CAM.fx, offset[1] / CAM.fy, 1]
    true_foe = PP + np.array([CAM.fx * d[0] / d[2], CAM.fy * d[1] / d[2]])
    assert np.linalg.norm(foe - true_foe) < 2.5


def test_foe_of_a_receding_camera_is_the_focus_of_contraction() -> None:
    flow, _ = scene_flow((60.0, -30.0), speed=-5.0, noise_px=0.05)
    mid = (flow.points0 + flow.points) / 2
    foe, found = estimate_foe(mid, flow.velocities, PP, FoeSettings(prior_px=1000.0), DT, 640)
    assert found and np.linalg.norm(foe - PP - np.array([60.0, -30.0])) < 3.0


def test_foe_falls_back_to_the_prior_without_translation() -> None:
    """A camera that only rotates: once derotated nothing but noise is left, and the
    noise's lines cross nowhere in particular."""
    omega = (0.3, -0.4, 0.8)
    flow, _ = scene_flow((0.0, 0.0), speed=0.0, omega=omega, noise_px=0.3)
    mid = (flow.points0 + flow.points) / 2
    foe, found = estimate_foe(mid, derotated(flow, omega), PP, FoeSettings(min_flow_px=0.5), DT)
    assert not found and np.array_equal(foe, PP)
    few, _ = scene_flow((40.0, 0.0), n=10)
    mid = (few.points0 + few.points) / 2
    assert estimate_foe(mid, few.velocities, PP, FoeSettings(), DT)[1] is False  # too few


def test_foe_centre_smooths_over_frames_and_starts_at_the_principal_point() -> None:
    centre = FoeCentre("foe", FoeSettings(smoothing=0.5, prior_px=1000.0))
    flow, _ = scene_flow((80.0, 0.0), noise_px=0.05)
    centre.terms(flow, CAM, "midpoint", None)
    assert centre.foe is not None and abs(centre.foe[0] - (PP[0] + 80)) < 3  # first: as found
    for seed in range(1, 8):
        centre.terms(scene_flow((20.0, 0.0), noise_px=0.05, seed=seed)[0], CAM, "midpoint", None)
    assert abs(centre.foe[0] - (PP[0] + 20)) < 3  # follows a change within a few frames
    fixed = FoeCentre("principal_point", FoeSettings())
    r, _ = fixed.terms(flow, CAM, "forward", None)
    np.testing.assert_allclose(r, flow.points - PP)
    assert fixed.foe is None


@pytest.mark.parametrize("kind", ["magnitude", "radial"])
def test_centre_foe_removes_the_bias_of_an_off_axis_heading(kind: str) -> None:
    """Heading 60 px right of the optical axis: measured from the principal point,
    tau of the features near the FOE is off by far more than from the FOE."""
    flow, tau_true = scene_flow((60.0, 0.0), noise_px=0.0)
    errors = {}
    for centre in ("principal_point", "foe"):
        if kind == "magnitude":
            est = MagnitudeTau(MagnitudeConfig(centre=centre, form="midpoint"))
        else:
            est = RadialTau(RadialConfig(centre=centre))
        field = est.estimate(flow, CAM, None)
        truth = dict(zip(flow.ids.tolist(), tau_true, strict=True))
        want = np.array([truth[i] for i in field.ids.tolist()])
        near = np.linalg.norm(field.points - PP - np.array([60.0, 0.0]), axis=1) < 120
        errors[centre] = float(np.median(np.abs(field.tau[near] / want[near] - 1)))
    assert errors["foe"] < 0.03 < 0.2 < errors["principal_point"]


def test_foe_settings_are_part_of_the_tau_config(registry: object) -> None:
    from tauframe.config.model import validate

    tau = {"type": "radial", "centre": "foe", "foe": {"inlier_deg": 3.0}}
    config = validate({"platform": {"type": "synthetic"}, "tau": tau}, registry, "x")
    assert config.tau.centre == "foe" and config.tau.foe.inlier_deg == 3.0


@pytest.mark.data
def test_foe_on_the_kitti_turn_is_closer_than_the_principal_point(shared_data: Path) -> None:
    """Derotated with the poses' angular velocity, the smoothed FOE of the flow is
    compared with the image of the poses' translation direction, frame by frame."""
    from tauframe.plugins.detectors.orb import OrbConfig, OrbDetector
    from tauframe.plugins.flow.pyrlk import PyrLK, PyrLKConfig
    from tauframe.plugins.platforms.replay import ReplayConfig, ReplayPlatform

    from tauframe.config.settings import Redetect
    from tauframe.core.tracker import Tracker

    platform = ReplayPlatform(ReplayConfig(path=str(shared_data / "kitti_turn_seq")))
    tracker = Tracker(
        OrbDetector(OrbConfig()),
        PyrLK(PyrLKConfig(win_size=21, max_level=3, fb_max_px=1.0)),
        Redetect(max_features=500, min_ratio=0.7, min_tracks=150),
    )
    est = RadialTau(RadialConfig(centre="foe", derotate=True))
    foe_err, pp_err, previous = [], [], None
    for frame in platform.frames():
        flow, _ = tracker.step(frame)
        assert frame.truth is not None and frame.truth.T_world_cam is not None
        T = frame.truth.T_world_cam
        if previous is not None and len(flow):
            est.estimate(flow, frame.camera, frame.omega)
            d = T[:3, :3].T @ (T[:3, 3] - previous[:3, 3])
            c = frame.camera
            true_foe = np.array([c.cx + c.fx * d[0] / d[2], c.cy + c.fy * d[1] / d[2]])
            foe = est.centre.foe if est.centre.foe is not None else np.array([c.cx, c.cy])
            foe_err.append(np.linalg.norm(foe - true_foe))
            pp_err.append(np.linalg.norm(np.array([c.cx, c.cy]) - true_foe))
        previous = T
    assert len(foe_err) == 50
    assert float(np.median(foe_err)) < 0.8 * float(np.median(pp_err))  # 8.0 vs 11.9 px


@pytest.mark.parametrize("kind", ["magnitude", "radial"])
def test_reject_deg_drops_features_off_the_translational_field(kind: str) -> None:
    """20 % of the features move on their own (random flow): ``reject_deg`` drops
    them (counted in n_dropped and, apart, in n_rejected), and with them the features
    whose tau is far off."""
    flow, tau_true = scene_flow((30.0, 10.0), noise_px=0.05, outliers=0.2, seed=3)
    truth = dict(zip(flow.ids.tolist(), tau_true, strict=True))
    spread, dropped, rejected = {}, {}, {}
    for reject in (None, 15.0):
        if kind == "magnitude":
            est: MagnitudeTau | RadialTau = MagnitudeTau(
                MagnitudeConfig(centre="foe", form="midpoint", reject_deg=reject)
            )
        else:
            est = RadialTau(RadialConfig(centre="foe", reject_deg=reject))
        field = est.estimate(flow, CAM, None)
        ratio = field.tau / np.array([truth[i] for i in field.ids.tolist()])
        spread[reject] = float(np.mean(np.abs(ratio - 1) > 0.25))  # far off
        dropped[reject] = field.n_dropped
        rejected[reject] = field.n_rejected
    # radial drops the outliers that move towards the centre already (negative tau)
    assert dropped[15.0] - dropped[None] > 20
    # counted apart too (frames.csv's n_rejected), a part of n_dropped
    assert rejected[None] == 0 and dropped[15.0] - dropped[None] <= rejected[15.0]
    assert rejected[15.0] <= dropped[15.0] and rejected[15.0] > 0.15 * len(flow)
    assert spread[15.0] < 0.05 < 0.1 < spread[None]  # magnitude: 3 % vs 20 %


# --- the FOE from a measured velocity (foe.source) ---------------------------------


def heading_of(offset: tuple[float, float]) -> np.ndarray:
    """A camera-frame velocity (5 m/s) whose image is PP + ``offset``."""
    d = np.array([offset[0] / CAM.fx, offset[1] / CAM.fy, 1.0])
    v: np.ndarray = 5.0 * d / np.linalg.norm(d)
    return v


def observed(source: str, velocity: np.ndarray | None) -> MagnitudeTau:
    from tauframe.core.types import Frame

    est = MagnitudeTau(MagnitudeConfig(centre="foe", form="midpoint", foe={"source": source}))
    image = np.zeros((CAM.height, CAM.width), np.uint8)
    est.observe(Frame(1, 0.1, image, CAM, velocity=velocity))
    return est


def test_foe_from_the_velocity_is_its_image_without_any_flow_estimate() -> None:
    """Noisy flow with 30 % outliers, heading 70 px right and 20 px down: the image of
    the measured velocity is the FOE exactly, where the flow's estimate is off (here
    it finds too few inliers and keeps the principal point)."""
    flow, _ = scene_flow((70.0, 20.0), noise_px=0.3, outliers=0.3, seed=5)
    est = observed("velocity", heading_of((70.0, 20.0)))
    est.estimate(flow, CAM, None)
    assert est.centre.foe is not None
    np.testing.assert_allclose(est.centre.foe, PP + np.array([70.0, 20.0]), atol=1e-9)
    from_flow = MagnitudeTau(MagnitudeConfig(centre="foe", form="midpoint"))
    from_flow.estimate(flow, CAM, None)  # too few inliers: it keeps the prior, PP
    used = PP if from_flow.centre.foe is None else from_flow.centre.foe
    assert float(np.linalg.norm(used - PP - np.array([70.0, 20.0]))) > 1.0


@pytest.mark.parametrize(
    ("velocity", "why"),
    [
        (None, "no odometry on this frame"),
        (np.array([0.0, 0.0, -2.0]), "backing"),
        (np.array([5.0, 0.0, 0.5]), "sideways: forward share 0.1 < min_forward 0.3"),
        (np.array([np.nan, 0.0, 1.0]), "not finite"),
    ],
)
def test_foe_from_the_velocity_falls_back_to_the_flow(
    velocity: np.ndarray | None, why: str
) -> None:
    flow, _ = scene_flow((40.0, 0.0), noise_px=0.05)
    est = observed("velocity", velocity)
    est.estimate(flow, CAM, None)
    assert est.centre.foe is not None, why
    assert float(np.linalg.norm(est.centre.foe - PP - np.array([40.0, 0.0]))) < 3.0, why


def test_foe_velocity_prior_and_which_stages_observe() -> None:
    """``velocity_prior``: the flow's estimate starts from the velocity's image (here a
    wrong one, 40 px off: the flow wins); only a stage whose FOE needs the frame's
    velocity has ``observe`` (the conformance checks treat observers apart)."""
    flow, _ = scene_flow((40.0, 0.0), noise_px=0.05)
    est = observed("velocity_prior", heading_of((80.0, 0.0)))
    est.estimate(flow, CAM, None)
    assert est.centre.foe is not None
    assert float(np.linalg.norm(est.centre.foe - PP - np.array([40.0, 0.0]))) < 3.0
    assert not hasattr(MagnitudeTau(MagnitudeConfig(centre="foe")), "observe")
    assert not hasattr(RadialTau(RadialConfig(foe={"source": "velocity"})), "observe")
    assert hasattr(RadialTau(RadialConfig(centre="foe", foe={"source": "velocity"})), "observe")


@pytest.mark.data
def test_foe_from_the_poses_velocity_on_the_kitti_excerpts(shared_data: Path) -> None:
    """What docs/perception.md reports: with the FOE at the image of the poses'
    velocity (configs/replay_kitti.yaml: exact derotation, the current frame's tau),
    every ROI of both KITTI excerpts is within 0.95-1.05x its independent truth
    (kitti_forward_ch8: disparity; kitti_turn_seq: the evaluator's corners, which
    cover most of the centre ROI's features)."""
    from tauframe.analysis.evaltau import evaluate, perception_config
    from tauframe.analysis.groundtruth import load_sequence
    from tauframe.extend.manager import load_registry

    registry = load_registry()
    sets = ["tau.centre=foe", "tau.foe.source=velocity"]
    got = {}
    for name, camera in (
        ("kitti_forward_ch8", "718.856,718.856,607.1928,185.2157"),
        ("kitti_turn_seq", None),
    ):
        path = shared_data / name
        config = perception_config("configs/replay_kitti.yaml", sets, path, registry)
        seq = load_sequence(path, camera, 0.573 if camera else None)
        got[name] = evaluate(seq, config, registry)
    ch8 = got["kitti_forward_ch8"]["per_roi"]
    assert all(0.95 <= s["value_ratio"] <= 1.05 for s in ch8.values()), ch8
    turn = got["kitti_turn_seq"]
    assert turn["truth"] == "corners", turn["truth"]
    assert all(0.95 <= s["value_ratio"] <= 1.05 for s in turn["per_roi"].values()), turn
    assert (
        turn["per_roi"]["c"]["value_frames"] >= 20 and turn["per_roi"]["c"]["truth_coverage"] > 0.8
    )


def test_pan_centre_is_where_the_body_heads_in_a_panned_camera() -> None:
    """centre: pan measures r from fx tan(pan) right of the principal point (a camera
    panned left of the body sees the body's heading to its right)."""
    import math

    from tauframe.plugins.tau.foe import CentreConfig, Centred

    from tauframe.core.types import CameraModel, Flow, Frame, Motion

    cam = CameraModel.from_hfov(320, 240, 1.518)
    pts = np.array([[100.0, 50.0], [250.0, 200.0]])
    flow = Flow(np.arange(2), pts, pts + 1.0, np.ones((2, 2)), np.ones(2, bool), 0.1)
    stage = Centred(CentreConfig(centre="pan"))
    image = np.zeros((240, 320), np.uint8)
    stage.observe(Frame(0, 0.0, image, cam, motion=Motion(pan=0.2)))
    r, _ = stage.terms(flow, cam, None, "forward")
    r0, _ = Centred(CentreConfig()).terms(flow, cam, None, "forward")
    assert (r0 - r)[:, 0] == pytest.approx([cam.fx * math.tan(0.2)] * 2)
    assert (r0 - r)[:, 1] == pytest.approx([0.0, 0.0])
    stage.observe(Frame(1, 0.1, image, cam))  # no encoder: the principal point
    assert stage.terms(flow, cam, None, "forward")[0] == pytest.approx(r0)
