"""``tauframe eval-tau PATH``: how close the configured perception's tau is to the truth.

It runs the config's tracker and tau estimator (the seed pipeline by default) over
a KITTI-style folder and compares each feature's tau with its true
time-to-transit at the same frame (:mod:`tauframe.analysis.groundtruth`), reporting the
ratio tau_est / tau_true: its median, inter-quartile range and count, overall and
per ROI of the config's layout, plus per ROI the median over frames of the ratio
of the ROI statistic (what a steering law sees) to the same statistic of the
truth. A ratio, not a difference, because tau spans 0.5 s to a minute across one
image and a steering law compares taus relative to each other.

Where poses (given or estimated by PnP) are known, the angular velocity between
frames is passed to the estimator, so ``--set tau.derotate=true`` evaluates
derotation with it.

With ``poses.txt`` the figure (the report's top level, ``truth: corners``) is a
truth independent of the scored tracks: the evaluator's own corners
(:mod:`tauframe.analysis.truthpoints`); the truth triangulated from the scored
tracks stays only as the labelled second number, ``self_consistent``. A TUM RGB-D
or EuRoC folder is evaluated through the replay platform instead, against its
depth maps (:mod:`tauframe.analysis.evaldepth`).
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence as Seq
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from tauframe.analysis.groundtruth import GroundTruth, RecordedSequence, load_sequence
from tauframe.analysis.truthpoints import CornerTruth
from tauframe.config.settings import PipelineConfig, RoiStatistics, StageConfig
from tauframe.core.geometry import angular_velocity, forward_speed, velocity
from tauframe.core.roistats import plain, read_rois
from tauframe.core.stages import STAGE_KINDS, RoiLayout, TauEstimator
from tauframe.core.tracker import Tracker
from tauframe.core.types import FloatArray, Frame, Roi, TauField
from tauframe.errors import UserError
from tauframe.extend.registry import Registry

PERCEPTION = tuple(k.section for k in STAGE_KINDS if k.perception)


def perception_config(
    config: str | None, sets: Seq[str], path: Path, registry: Registry
) -> PipelineConfig:
    """The pipeline config to evaluate; sections it lacks are the seed pipeline's, so
    ``--set tau.derotate=true`` works without a config file. Its platform is ignored
    (eval-tau supplies the frames) and defaults to a replay of PATH to validate."""
    from tauframe.config.loader import read_yaml
    from tauframe.config.model import DEFAULTS, validate
    from tauframe.config.overrides import apply_overrides

    data: dict[str, Any] = read_yaml(Path(config)) if config else {}
    for section in PERCEPTION:
        data.setdefault(section, {"type": DEFAULTS[section]})
    data.setdefault("platform", {"type": "replay", "path": str(path)})
    source = config or "eval-tau"
    found = validate(apply_overrides(data, sets, source), registry, source)
    names = [r.name for r in registry.build("rois", found.rois).regions(640, 480)]
    rois: RoiStatistics = found.rois
    for roi in sorted(set(rois.estimator_rois or ()) - set(names)):
        raise UserError(
            f"{source}: rois.estimator_rois: ROI {roi!r} is not in the layout"
            f" (ROIs: {', '.join(names)})"
        )
    return found


def ratio_stats(ratios: FloatArray) -> dict[str, Any]:
    if not len(ratios):
        return {"median_ratio": None, "iqr": None, "q25": None, "q75": None, "n": 0}
    q25, q50, q75 = np.percentile(ratios, [25, 50, 75])
    return {
        "median_ratio": _r(q50),
        "iqr": _r(q75 - q25),
        "q25": _r(q25),
        "q75": _r(q75),
        "n": len(ratios),
    }


def _r(x: float | None, digits: int = 4) -> float | None:
    return None if x is None or not math.isfinite(x) else round(float(x), digits)


def evaluate(
    seq: RecordedSequence,
    config: PipelineConfig,
    registry: Registry,
    speed: float | None = None,
    views: int = 5,
    max_reproj: float = 2.0,
    max_frames: int | None = None,
    parallax: tuple[float, float] = (3.0, 0.0),
) -> dict[str, Any]:
    """Run the perception over ``seq`` and score its tau against the truth; ``parallax``:
    the corner truth's conditioning test (ratio to the residual, minimum angle in deg)."""
    c = config

    def stage(kind: str, cfg: StageConfig) -> Any:
        return registry.build(kind, cfg)

    tracker = Tracker(stage("detector", c.detector), stage("flow", c.flow), c.supervisor.redetect)
    tau: TauEstimator = stage("tau", c.tau)
    observe = getattr(tau, "observe", None)  # e.g. foe.source: velocity
    layout: RoiLayout = stage("rois", c.rois)
    stats: RoiStatistics = c.rois
    regions = layout.regions(seq.camera.width, seq.camera.height)
    truth = GroundTruth(seq, speed, views, max_reproj)
    # with poses, a second truth from the evaluator's own corners (truthpoints)
    ratio, angle = parallax
    corners = (
        CornerTruth(seq.camera, views, min_parallax_ratio=ratio, min_parallax_deg=angle)
        if seq.poses is not None
        else None
    )
    ind = Scores(regions)
    est: list[FloatArray] = []
    true: list[FloatArray] = []
    where: list[FloatArray] = []
    value_ratios: dict[str, list[float]] = {r.name: [] for r in regions}
    motion: list[dict[str, Any]] = []
    n_dropped = n_rejected = n_tau = 0
    n = len(seq.files) if max_frames is None else min(max_frames, len(seq.files))
    for k in range(n):
        frame = Frame(k, float(seq.times[k]), _image(seq, k), seq.camera)
        flow, _ = tracker.step(frame)
        if k == 0:
            truth.start(tracker.tracks.ids, tracker.tracks.points)
            if corners is not None:
                corners.step(0, frame.image, truth.poses)
            continue
        pose = truth.step(k, flow.ids, flow.points0, flow.points)
        if corners is not None:
            corners.step(k, frame.image, truth.poses)
        dt = float(seq.times[k] - seq.times[k - 1])
        prev = truth.poses[k - 1]
        omega = None if truth.source == "speed" else angular_velocity(prev, pose, dt)
        v = forward_speed(prev, pose, dt)
        rotation = math.degrees(float(np.linalg.norm(omega)) * dt) if omega is not None else None
        motion.append({"frame": k, "forward_m": _r(v * dt), "rotation_deg": _r(rotation, 3)})
        if observe is not None:  # a stage that reads the frame: the poses' velocity
            vel = None if truth.source == "speed" else velocity(prev, pose, dt)
            observe(Frame(k, frame.t, frame.image, seq.camera, omega, velocity=vel))
        field = tau.estimate(flow, seq.camera, omega)
        n_dropped += field.n_dropped
        n_rejected += field.n_rejected
        n_tau += len(field)
        if v <= 1e-6 or not len(field):
            continue
        sel = np.isin(flow.ids, field.ids)
        depth = dict(
            zip(
                flow.ids[sel].tolist(),
                truth.depth(k, flow.ids[sel], flow.points0[sel], flow.points[sel]),
                strict=True,
            )
        )
        tt = np.array([depth[i] for i in field.ids.tolist()]) / v
        ok = np.isfinite(tt) & (tt > 0)
        est.append(field.tau[ok])
        true.append(tt[ok])
        where.append(field.points[ok])
        _roi_values(field, ok, tt, regions, stats, value_ratios)
        if corners is not None:
            ind.add(field, corners.depth_at(field.points) / v, regions, stats)
    e, t = np.concatenate([np.zeros(0), *est]), np.concatenate([np.zeros(0), *true])
    pts = np.concatenate([np.zeros((0, 2)), *where])
    ratios = e / t
    per_roi = {}
    for roi in regions:
        inside = roi.contains(pts)
        vr = value_ratios[roi.name]
        per_roi[roi.name] = {
            **ratio_stats(ratios[inside]),
            "value_ratio": _r(float(np.median(vr))) if vr else None,
            "value_frames": len(vr),
        }
    first = motion[0]["forward_m"] if motion else None
    common = {
        "path": str(seq.path),
        "frames": n,
        "tau": c.tau.model_dump(mode="json"),
        "rois": c.rois.model_dump(mode="json"),
        "n_tau": n_tau,
        "n_dropped": n_dropped,
        "n_rejected": n_rejected,
        "speed_m_per_frame": speed if speed is not None else first,
        "motion": motion,
    }
    from_tracks = {
        "truth": truth.source + ("+depth" if seq.depth0 is not None else ""),
        **ratio_stats(ratios),
        "n_no_truth": n_tau - len(ratios),
        "per_roi": per_roi,
    }
    if corners is None:  # depth (disparity) or an assumed speed: the one truth there is
        return {**common, **from_tracks}
    primary = {**ind.report(regions), "parallax_ratio": ratio, "min_parallax_deg": angle}
    # the independent truth is the figure; the truth triangulated from the scored
    # tracks stays only as the labelled second number
    return {
        **common,
        **primary,
        "n_no_truth": n_tau - primary["n"],
        "self_consistent": from_tracks,
    }


class Scores:
    """Ratios against the independent truth: per feature (the evaluator's depth near
    it) and per ROI (the ROI statistic of the estimates over that of the truths, on
    the features that have one).

    Not against a truth over the whole ROI: the evaluator's points with a reliable
    depth are a biased sample of a ROI (near the focus of expansion only the near
    ones have parallax), so on kitti_turn_seq that ratio read 2.3x in the centre ROI
    for estimates that are 1.0-1.2x feature by feature."""

    def __init__(self, regions: list[Roi]) -> None:
        self.ratios: list[FloatArray] = []
        self.where: list[FloatArray] = []
        self.values: dict[str, list[float]] = {r.name: [] for r in regions}
        self.coverage: dict[str, list[float]] = {r.name: [] for r in regions}

    def add(
        self, field: TauField, tt: FloatArray, regions: list[Roi], stats: RoiStatistics
    ) -> None:
        ok = np.isfinite(tt) & (tt > 0)
        self.ratios.append(field.tau[ok] / tt[ok])
        self.where.append(field.points[ok])
        _roi_values(field, ok, tt, regions, stats, self.values)
        for roi in regions:
            inside = roi.contains(field.points)
            if inside.sum() >= stats.min_count:
                self.coverage[roi.name].append(float((inside & ok).sum() / inside.sum()))

    def report(self, regions: list[Roi]) -> dict[str, Any]:
        ratios = np.concatenate([np.zeros(0), *self.ratios])
        pts = np.concatenate([np.zeros((0, 2)), *self.where])
        per_roi = {}
        for roi in regions:
            n, vr = roi.name, self.values[roi.name]
            per_roi[n] = {
                **ratio_stats(ratios[roi.contains(pts)]),
                "value_ratio": _r(float(np.median(vr))) if vr else None,
                "value_frames": len(vr),
                "truth_coverage": _r(float(np.median(c)), 3) if (c := self.coverage[n]) else None,
            }
        return {"truth": "corners", **ratio_stats(ratios), "per_roi": per_roi}


def _image(seq: RecordedSequence, k: int) -> Any:
    from tauframe.errors import DataError
    from tauframe.io.datafiles import read_image, unreadable

    image, said = read_image(seq.files[k])  # libpng's words in tauframe's one line
    if image is None:
        raise DataError(unreadable(seq.files[k], k, said))
    if image.shape != (seq.camera.height, seq.camera.width):
        raise DataError(
            f"{seq.files[k]}: frame {k}: size {image.shape[1]}x{image.shape[0]} differs"
            f" from frame 0's {seq.camera.width}x{seq.camera.height}"
        )
    return image


def _roi_values(
    field: TauField,
    ok: Any,
    tt: FloatArray,
    regions: list[Roi],
    stats: RoiStatistics,
    out: dict[str, list[float]],
) -> None:
    """Per ROI, the ROI statistic of the estimates over that of the truth, on the same
    features (those with a truth). The truth is always the plain statistic of the true
    taus: a region-level estimator (``rois.estimator``) is scored against the ROI's
    true tau, not against its own definition applied to the truth."""
    got = read_rois(field.subset(ok), regions, stats)
    want = read_rois(field.subset(ok, tt[ok]), regions, plain(stats))
    for name, reading in got.items():
        ref = want[name].value
        if reading.value is not None and ref is not None and ref > 0:
            out[name].append(reading.value / ref)


# --- the command ---------------------------------------------------------------


@dataclass(frozen=True)
class EvalOptions:
    """``tauframe eval-tau``'s options besides the folder (same defaults)."""

    config: str | None = None  # pipeline YAML; default: the seed pipeline
    sets: tuple[str, ...] = ()
    camera: str | None = None  # FX,FY,CX,CY without calib.txt
    baseline: float | None = None  # stereo baseline, m (default: from calib.txt P1)
    fps: float = 10.0  # without times.txt
    speed: float | None = None  # m/frame: no poses.txt, assume straight motion
    views: int = 5  # tracked positions triangulated per feature
    max_reproj_px: float = 2.0
    max_frames: int | None = None
    parallax_ratio: float = 3.0  # the corner truth's conditioning (truthpoints)
    min_parallax_deg: float = 0.0


def eval_tau_command(path: Path, opts: EvalOptions, as_json: bool = False) -> int:
    """``tauframe eval-tau``: the report on stdout, as a table or one JSON object."""
    from tauframe.analysis.evaldepth import evaluate_recording, is_dataset, print_recording_report
    from tauframe.analysis.groundtruth import parse_camera
    from tauframe.extend import manager

    if opts.views < 2:
        raise UserError(f"--views: at least 2 views are needed to triangulate (got {opts.views})")
    if opts.max_frames is not None and opts.max_frames < 2:
        raise UserError(f"--max-frames: at least 2 frames are needed (got {opts.max_frames})")
    if opts.fps <= 0 or opts.max_reproj_px <= 0 or (opts.speed is not None and opts.speed <= 0):
        raise UserError("--fps, --max-reproj-px and --speed must be > 0")
    path = path.expanduser()
    registry = manager.load_registry()
    config = perception_config(opts.config, opts.sets, path, registry)
    if is_dataset(path):  # TUM RGB-D, EuRoC: the replay's frames, depth-map truth
        camera = parse_camera(opts.camera) if opts.camera else None
        found = evaluate_recording(path, config, registry, camera, opts.max_frames)
        if as_json:
            print(json.dumps(found))
        else:
            print_recording_report(found)
        return 0
    seq = load_sequence(path, opts.camera, opts.baseline, opts.fps)
    if opts.speed is not None and seq.poses is not None:
        raise UserError(f"--speed: {path} has poses.txt; --speed is for folders without poses")
    if opts.parallax_ratio < 0 or opts.min_parallax_deg < 0:
        raise UserError("--parallax-ratio and --min-parallax-deg must be >= 0")
    args = (opts.speed, opts.views, opts.max_reproj_px, opts.max_frames)
    report = evaluate(seq, config, registry, *args, (opts.parallax_ratio, opts.min_parallax_deg))
    if as_json:
        print(json.dumps(report))
    else:
        print_report(report)
    return 0


def print_report(report: dict[str, Any]) -> None:
    """The primary truth's table (with poses: the evaluator's own corners, independent
    of the scored tracks), then, where there is one, the self-consistent truth from the
    scored tracks as the labelled second number."""
    from rich.console import Console

    tau = report["tau"]
    title = f"eval-tau {report['path']}  (tau: {tau.get('type')}"
    title += f", derotate={tau.get('derotate')}"
    console = Console()
    second = report.get("self_consistent")
    if second is not None:
        console.print(_table(f"{title}, truth: the evaluator's own corners)", report))
        console.print(
            _table(
                f"{title}, second number, self-consistent: truth triangulated from the"
                f" scored tracks ({second['truth']}))",
                second,
            )
        )
    else:
        console.print(_table(f"{title}, truth: {report['truth']})", report))
    speed = report["speed_m_per_frame"]
    console.print(
        f"frames {report['frames']}, tau values {report['n_tau']} ({report['n_no_truth']} without"
        f" truth, {report['n_dropped']} dropped by the estimator, {report['n_rejected']} of"
        f" them as ego-motion outliers), forward motion {speed} m/frame from frame 0 to 1"
    )


def _table(title: str, report: dict[str, Any]) -> Any:
    from rich.table import Table

    table = Table(title=title)
    for col in ("roi", "median ratio", "IQR", "q25", "q75", "n", "ROI value ratio"):
        table.add_column(col, justify="left" if col == "roi" else "right")
    rows = [
        ("all", report, None),
        *((k, v, v["value_ratio"]) for k, v in report["per_roi"].items()),
    ]
    for name, s, value in rows:
        cells = [s["median_ratio"], s["iqr"], s["q25"], s["q75"], s["n"], value]
        table.add_row(name, *("-" if x is None else str(x) for x in cells))
    return table
