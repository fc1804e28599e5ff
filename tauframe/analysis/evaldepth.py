"""``eval-tau`` on a recording that comes with a depth map per frame (TUM RGB-D) or
only with the camera's rotation (EuRoC's gyro): the frames, angular velocity and
truth are the replay platform's, exactly what ``tauframe run`` would see.

The truth is independent of the evaluated tracks: a feature's true tau is the
recorded depth at its pixel over the forward speed from the motion capture, Z / v,
and a ROI's true value is the median of Z / v over the region's pixels with a
depth reading (not over the tracked features), so a tracking error or a moving
object cannot bias truth and estimate alike.

Besides the ratios, it counts per ROI how often the reading says "no approach":
no value (too few features) or a tau of at least ``no_approach_s``. On a camera
that rotates without translating (tum_fr1_rpy) every true tau is far above that,
so this fraction is the score: raw flow reads phantom approach, derotated flow
should not.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from tauframe.analysis.evaltau import ratio_stats
from tauframe.config.settings import Intrinsics, PipelineConfig, RoiStatistics
from tauframe.core.roistats import read_rois
from tauframe.core.stages import RoiLayout, TauEstimator
from tauframe.core.tracker import Tracker
from tauframe.core.types import FloatArray, Roi
from tauframe.errors import UserError
from tauframe.extend.registry import Registry

#: a region reading at least this (s) says nothing is approaching
NO_APPROACH_S = 20.0
#: forward speeds below this (m/s) are no translation: the true tau is infinite
MIN_SPEED = 1e-3


def is_dataset(path: Path) -> bool:
    """A TUM RGB-D or EuRoC/ASL folder (the replay platform's ``tum`` / ``euroc``)."""
    return (path / "rgb.txt").is_file() or any(
        (root / "cam0" / "data.csv").is_file() for root in (path / "mav0", path)
    )


def evaluate_recording(
    path: Path,
    config: PipelineConfig,
    registry: Registry,
    camera: tuple[float, float, float, float] | None = None,
    max_frames: int | None = None,
    no_approach_s: float = NO_APPROACH_S,
) -> dict[str, Any]:
    """Run the config's perception over the replay of ``path`` and score it."""
    c = config
    if c.platform.type != "replay":
        raise UserError(
            f"eval-tau: {path} is a TUM or EuRoC folder, read by the replay platform;"
            f" the config's platform is {c.platform.type!r}"
        )
    update: dict[str, Any] = {"path": str(path)}
    if camera is not None:
        update["camera"] = Intrinsics(fx=camera[0], fy=camera[1], cx=camera[2], cy=camera[3])
    section = c.platform.model_copy(update=update)
    platform = registry.build("platform", section)
    tracker = Tracker(
        registry.build("detector", c.detector),
        registry.build("flow", c.flow),
        c.supervisor.redetect,
    )
    tau: TauEstimator = registry.build("tau", c.tau)
    observe = getattr(tau, "observe", None)
    layout: RoiLayout = registry.build("rois", c.rois)
    stats: RoiStatistics = c.rois
    regions: list[Roi] = []
    ratios: list[FloatArray] = []
    where: list[FloatArray] = []
    readings: dict[str, list[float | None]] = {}
    value_ratios: dict[str, list[float]] = {}
    motion: list[dict[str, Any]] = []
    n = n_tau = n_dropped = n_rejected = 0
    previous_t: float | None = None
    with platform:
        for frame in platform.frames():
            if max_frames is not None and n >= max_frames:
                break
            n += 1
            if not regions:
                regions = layout.regions(frame.camera.width, frame.camera.height)
                readings = {r.name: [] for r in regions}
                value_ratios = {r.name: [] for r in regions}
            flow, _ = tracker.step(frame)
            dt = frame.t - previous_t if previous_t is not None else 0.0
            previous_t = frame.t
            if not len(flow) and n == 1:
                continue
            if observe is not None:  # a stage that reads the frame (its velocity)
                observe(frame)
            field = tau.estimate(flow, frame.camera, frame.omega)
            n_tau += len(field)
            n_dropped += field.n_dropped
            n_rejected += field.n_rejected
            got = read_rois(field, regions, stats)
            for name, r in got.items():
                readings[name].append(r.value)
            truth = frame.truth
            v = truth.v_forward if truth is not None else None
            w = float(np.linalg.norm(frame.omega)) if frame.omega is not None else None
            motion.append(
                {
                    "frame": frame.index,
                    "forward_m": _r(v * dt if v is not None else None),
                    "rotation_deg": _r(math.degrees(w * dt) if w is not None else None, 3),
                }
            )
            if truth is None or truth.depth is None or v is None or v < MIN_SPEED:
                continue
            tt = _depth_at(truth.depth, field.points) / v
            ok = np.isfinite(tt) & (tt > 0)
            ratios.append(field.tau[ok] / tt[ok])
            where.append(field.points[ok])
            for roi in regions:
                want = _roi_truth(truth.depth, roi) / v
                value = got[roi.name].value
                if value is not None and math.isfinite(want) and want > 0:
                    value_ratios[roi.name].append(value / want)
    all_ratios = np.concatenate([np.zeros(0), *ratios])
    pts = np.concatenate([np.zeros((0, 2)), *where])
    per_roi: dict[str, Any] = {}
    for roi in regions:
        values = readings[roi.name]
        quiet = sum(1 for x in values if x is None or x >= no_approach_s)
        vr = value_ratios[roi.name]
        per_roi[roi.name] = {
            **ratio_stats(all_ratios[roi.contains(pts)]),
            "value_ratio": _r(float(np.median(vr))) if vr else None,
            "value_frames": len(vr),
            "readings": len(values),
            "no_reading": sum(1 for x in values if x is None),
            "no_approach": _r(quiet / len(values)) if values else None,
        }
    total = sum(s["readings"] for s in per_roi.values())
    quiet_total = sum(
        1 for vals in readings.values() for x in vals if x is None or x >= no_approach_s
    )
    return {
        "path": str(path),
        "frames": n,
        "truth": "depth" if ratios else "none (no forward motion or no depth)",
        "tau": c.tau.model_dump(mode="json"),
        "rois": c.rois.model_dump(mode="json"),
        **ratio_stats(all_ratios),
        "n_tau": n_tau,
        "n_no_truth": n_tau - len(all_ratios),
        "n_dropped": n_dropped,
        "n_rejected": n_rejected,
        "no_approach_s": no_approach_s,
        "no_approach": _r(quiet_total / total) if total else None,
        "speed_m_per_frame": motion[0]["forward_m"] if motion else None,
        "motion": motion,
        "per_roi": per_roi,
    }


def _depth_at(depth: FloatArray, points: FloatArray) -> FloatArray:
    h, w = depth.shape
    xi = np.clip(np.rint(points[:, 0]).astype(int), 0, w - 1)
    yi = np.clip(np.rint(points[:, 1]).astype(int), 0, h - 1)
    z: FloatArray = depth[yi, xi]
    return z


def _roi_truth(depth: FloatArray, roi: Roi) -> float:
    """Median depth over the region's pixels that have a reading."""
    h, w = depth.shape
    x0, x1 = max(0, int(roi.x0)), min(w, math.ceil(roi.x1))
    y0, y1 = max(0, int(roi.y0)), min(h, math.ceil(roi.y1))
    patch = depth[y0:y1, x0:x1]
    patch = patch[np.isfinite(patch)]
    return float(np.median(patch)) if patch.size else math.nan


def _r(x: float | None, digits: int = 4) -> float | None:
    return None if x is None or not math.isfinite(x) else round(float(x), digits)


def print_recording_report(report: dict[str, Any]) -> None:
    from rich.console import Console
    from rich.table import Table

    tau = report["tau"]
    title = f"eval-tau {report['path']}  (tau: {tau.get('type')}"
    title += f", derotate={tau.get('derotate')}, truth: {report['truth']})"
    table = Table(title=title)
    cols = ("roi", "no approach", "readings", "median ratio", "IQR", "n", "ROI value ratio")
    for col in cols:
        table.add_column(col, justify="left" if col == "roi" else "right")
    rows = [("all", report, None, report["no_approach"], None)]
    rows += [
        (k, v, v["value_ratio"], v["no_approach"], v["readings"])
        for k, v in report["per_roi"].items()
    ]
    for name, s, value, quiet, count in rows:
        cells = [quiet, count, s["median_ratio"], s["iqr"], s["n"], value]
        table.add_row(name, *("-" if x is None else str(x) for x in cells))
    console = Console()
    console.print(table)
    console.print(
        f"frames {report['frames']}, tau values {report['n_tau']} ({report['n_no_truth']} without"
        f" truth, {report['n_dropped']} dropped by the estimator); 'no approach': no reading"
        f" or tau >= {report['no_approach_s']} s"
    )
