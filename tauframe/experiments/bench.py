"""``tauframe bench``: the perception step's cost, and what the framework adds to it.

The framework path is the real thing: a :class:`~tauframe.core.pipeline.Pipeline` built
from a config, timed over exactly the lines its loop times (tracker, tau, ROI
readings). The bare path (:mod:`tauframe.experiments.benchbare`) makes the same OpenCV calls
and the same arithmetic with plain arrays. Both run on the same pre-rendered
synthetic frames; their ratio is the framework's overhead, and their readings must
agree frame by frame, or the comparison would be between two different methods.
"""

from __future__ import annotations

import dataclasses
import json
import math
import statistics
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, cast

import cv2
import numpy as np

from tauframe.config.loader import read_yaml
from tauframe.config.model import DEFAULTS, validate
from tauframe.config.overrides import apply_overrides
from tauframe.config.settings import MAX_FEATURES, PipelineConfig
from tauframe.core.roistats import read_rois
from tauframe.core.stages import Detector, FlowEstimator
from tauframe.core.synthetic import PlaneScene
from tauframe.core.types import BoolArray, FloatArray, Frame, Image
from tauframe.errors import UserError
from tauframe.experiments.benchbare import BareUnsupported, Result, bare_loop, readings_agree
from tauframe.extend.registry import Registry


@dataclass(frozen=True)
class BenchOptions:
    """What ``tauframe bench`` measures (its options, with the same defaults)."""

    size: str = "640x480"  # WIDTHxHEIGHT
    features: int = 300  # max_features
    frames: int = 200
    threads: int = 1  # cv2.setNumThreads
    repeat: int = 3  # passes of each path; per-frame minimum
    config: Path | None = None  # default: the seed pipeline
    sets: tuple[str, ...] = ()


#: the largest frame side (the simulator's camera limit), and the most bytes the
#: rendered sequence may take: the frames are all rendered before the first is timed
MAX_SIDE = 4096
MAX_SEQUENCE_BYTES = 2 * 1024**3


def parse_size(text: str) -> tuple[int, int]:
    w, sep, h = text.lower().partition("x")
    if not (sep and w.isdigit() and h.isdigit() and int(w) >= 64 and int(h) >= 48):
        raise UserError(
            f"--size: expected WIDTHxHEIGHT of at least 64x48, e.g. 640x480 (got {text!r})"
        )
    if int(w) > MAX_SIDE or int(h) > MAX_SIDE:
        raise UserError(f"--size: at most {MAX_SIDE}x{MAX_SIDE} (got {text!r})")
    return int(w), int(h)


def scene_for(width: int, height: int, frames: int) -> PlaneScene:
    """The standard sequence: approach a textured plane at 1 m/s, 30 Hz, ending no
    closer than a third of the start distance (features stream out at the edges,
    so re-detection happens, but the frames stay trackable)."""
    z0 = max(12.0, 1.5 * frames / 30.0)
    return PlaneScene(width=width, height=height, fps=30.0, z0=z0, v=1.0, seed=0)


def render(scene: PlaneScene, n: int) -> list[Frame]:
    # truth (a float64 depth map per frame) is dropped: 2.4 MB a frame at 640x480
    return [dataclasses.replace(f, truth=None) for f in scene.frames(n)]


def bench_config(options: BenchOptions, registry: Registry, scene: PlaneScene) -> PipelineConfig:
    """The user's config (or the seed pipeline) on the bench's own synthetic platform,
    with max_features = --features; --set applies last, so it can change anything."""
    source = str(options.config) if options.config else "bench"
    data: dict[str, Any] = read_yaml(options.config) if options.config else {}
    for section, name in DEFAULTS.items():
        # so --set flow.fb_max_px=null works without a config naming the flow stage
        if not isinstance(data.get(section), dict):
            data[section] = {"type": name}
    data["platform"] = {
        "type": "synthetic",
        "width": scene.width,
        "height": scene.height,
        "fps": scene.fps,
        "frames": options.frames,
        "distance_m": scene.z0,
        "speed": scene.v,
    }
    sup = dict(data.get("supervisor") or {})
    redetect = dict(sup.get("redetect") or {})
    redetect["max_features"] = options.features
    # steady-state frames are LK-only: re-detect below 70 % (default min_ratio), and
    # never because a min_tracks above the feature count asks for it every frame
    redetect.setdefault("min_tracks", options.features // 2)
    sup["redetect"] = redetect
    data["supervisor"] = sup
    return validate(apply_overrides(data, options.sets, source), registry, source)


def framework_pass(
    config: PipelineConfig, registry: Registry, frames: Sequence[Frame]
) -> Iterator[Result]:
    """Pipeline.perceive (the perception half of Pipeline.run), timed the same way."""
    from tauframe.core.pipeline import Pipeline

    return _framework_frames(Pipeline(config, registry, "bench"), frames)


def _framework_frames(pipe: Any, frames: Sequence[Frame]) -> Iterator[Result]:
    clock = time.perf_counter
    for frame in frames:
        start = clock()
        p = pipe.perceive(frame)
        ms = (clock() - start) * 1e3
        values = tuple((r.name, r.value, r.count) for r in p.readings.values())
        yield Result(ms, p.redetected, len(pipe.tracker.tracks), values)


class _TimedDetector:
    """Forwards to a detector and records each call's wall time (stage pass only)."""

    def __init__(self, inner: Detector, sink: list[float]) -> None:
        self.inner, self.sink = inner, sink
        self.name = inner.name

    def detect(self, image: Image, mask: Image | None, max_points: int) -> FloatArray:
        start = time.perf_counter()
        out = self.inner.detect(image, mask, max_points)
        self.sink.append((time.perf_counter() - start) * 1e3)
        return out


class _TimedFlow:
    """Forwards to a flow stage and records each call's wall time (stage pass only)."""

    def __init__(self, inner: FlowEstimator, sink: list[float]) -> None:
        self.inner, self.sink = inner, sink
        self.name = inner.name

    def track(self, prev: Image, image: Image, points: FloatArray) -> tuple[FloatArray, BoolArray]:
        start = time.perf_counter()
        out = self.inner.track(prev, image, points)
        self.sink.append((time.perf_counter() - start) * 1e3)
        return out


def stage_pass(
    config: PipelineConfig, registry: Registry, frames: Sequence[Frame]
) -> dict[str, float]:
    """Per-stage medians: detect over the frames that re-detect, the rest over all."""
    from tauframe.core.pipeline import Pipeline

    pipe = Pipeline(config, registry, "bench")
    detect: list[float] = []
    track: list[float] = []
    tracker = pipe.tracker
    tracker.detector = cast(Detector, _TimedDetector(tracker.detector, detect))
    tracker.flow = cast(FlowEstimator, _TimedFlow(tracker.flow, track))
    times: dict[str, list[float]] = {"tracker_ms": [], "tau_ms": [], "rois_ms": []}
    clock = time.perf_counter
    for frame in frames:
        t0 = clock()
        flow, _ = tracker.step(frame)
        t1 = clock()
        field = pipe.tau.estimate(flow, frame.camera, frame.omega)
        t2 = clock()
        regions = pipe.regions(frame.camera.width, frame.camera.height)
        read_rois(field, regions, pipe.stats, frame.camera)
        t3 = clock()
        times["tracker_ms"].append((t1 - t0) * 1e3)
        times["tau_ms"].append((t2 - t1) * 1e3)
        times["rois_ms"].append((t3 - t2) * 1e3)
    out = {k: _median(v) for k, v in times.items()}
    out["flow_ms"] = _median(track)
    out["detect_ms"] = _median(detect)
    out["detect_calls"] = float(len(detect))
    return {k: round(v, 4) for k, v in out.items()}


def _median(values: Sequence[float]) -> float:
    return float(statistics.median(values)) if values else math.nan


def lockstep(
    config: PipelineConfig, registry: Registry, frames: Sequence[Frame], rects: Any, repeat: int
) -> tuple[list[list[Result]], list[list[Result]] | None, str | None]:
    """Both paths over the frames, ``repeat`` times, in lock-step: frame by frame, the
    one going first alternating with the frame and the pass (the first to touch a
    frame pays for bringing it into cache), so load from other processes and cache
    effects hit both alike."""
    fw: list[list[Result]] = []
    bare: list[list[Result]] = []
    note = None
    for r in range(repeat):
        f_iter = framework_pass(config, registry, frames)
        try:
            b_iter: Iterator[Result] | None = bare_loop(config, frames, rects)
        except BareUnsupported as exc:
            b_iter, note = None, str(exc)
        f_run: list[Result] = []
        b_run: list[Result] = []
        for i in range(len(frames)):
            bare_first = (i + r) % 2 == 1
            if b_iter is not None and bare_first:
                b_run.append(next(b_iter))
            f_run.append(next(f_iter))
            if b_iter is not None and not bare_first:
                b_run.append(next(b_iter))
        fw.append(f_run)
        if b_iter is not None:
            bare.append(b_run)
    return fw, (bare or None), note


def per_frame_min(passes: list[list[Result]]) -> list[float]:
    """The per-frame minimum over repeated passes: the cost without interference from
    whatever else the machine ran meanwhile."""
    return [min(p[i].ms for p in passes) for i in range(len(passes[0]))]


def summarise(
    fw: list[list[Result]], bare: list[list[Result]] | None, stages: dict[str, float]
) -> dict[str, Any]:
    ref = fw[0]
    fw_ms = per_frame_min(fw)
    bare_ms = per_frame_min(bare) if bare else None
    redo = [r.redetected for r in ref]

    def block(select: Callable[[int], bool]) -> dict[str, Any]:
        idx = [i for i in range(len(ref)) if select(i)]
        ms = _median([fw_ms[i] for i in idx])
        b = _median([bare_ms[i] for i in idx]) if bare_ms else math.nan
        return {
            "frames": len(idx),
            "ms_per_frame": _round(ms),
            "fps": _round(1e3 / ms) if idx else None,
            "bare_ms_per_frame": _round(b),
            "overhead_ratio": _round(ms / b) if bare_ms and idx else None,
        }

    every = block(lambda i: True)
    return {
        **every,
        "steady": block(lambda i: not redo[i]),
        "redetect": block(lambda i: redo[i]),
        "tracks_median": _median([r.n_tracks for r in ref]),
        "stages": stages,
        "agree": readings_agree(fw[0], bare[0]) if bare else None,
    }


def _round(x: float) -> float | None:
    return None if not math.isfinite(x) else round(x, 4)


def run_bench(options: BenchOptions, registry: Registry) -> dict[str, Any]:
    width, height = parse_size(options.size)
    for flag, value, least, most in (
        ("--features", options.features, 1, MAX_FEATURES),
        ("--frames", options.frames, 2, 100_000),
    ):
        if value < least:
            raise UserError(f"{flag}: must be at least {least} (got {value})")
        if value > most:
            raise UserError(f"{flag}: must be at most {most} (got {value})")
    if options.threads < 1 or options.repeat < 1:
        raise UserError(
            f"--threads and --repeat: must be at least 1 (got {options.threads}, {options.repeat})"
        )
    if options.threads > 1024 or options.repeat > 1000:
        raise UserError(
            f"--threads and --repeat: at most 1024 and 1000 (got {options.threads},"
            f" {options.repeat})"
        )
    need = width * height * options.frames
    if need > MAX_SEQUENCE_BYTES:  # checked before rendering: not a MemoryError in 30 s
        raise UserError(
            f"--size {width}x{height} --frames {options.frames}: the sequence would take"
            f" {need / 1024**3:.1f} GiB; at most {MAX_SEQUENCE_BYTES / 1024**3:.0f} GiB"
            " (fewer frames or smaller ones)"
        )
    scene = scene_for(width, height, options.frames)
    config = bench_config(options, registry, scene)
    frames = render(scene, options.frames)
    from tauframe.core.pipeline import Pipeline

    regions = Pipeline(config, registry, "bench").regions(width, height)
    rects = [(r.name, r.x0, r.y0, r.x1, r.y1) for r in regions]
    previous = cv2.getNumThreads()
    cv2.setNumThreads(options.threads)
    try:
        fw, bare, note = lockstep(config, registry, frames, rects, options.repeat)
        runs = [stage_pass(config, registry, frames) for _ in range(options.repeat)]
        stages = {k: min(r[k] for r in runs) for k in runs[0]}
    finally:
        cv2.setNumThreads(previous)
    c = config
    report: dict[str, Any] = {
        "frame_size": f"{width}x{height}",
        "n_features": options.features,
        "n_frames": options.frames,
        "threads": options.threads,
        "repeat": options.repeat,
        "pipeline": {
            "detector": c.detector.type,
            "flow": c.flow.type,
            "fb_max_px": getattr(c.flow, "fb_max_px", None),
            "tau": c.tau.type,
            "rois": c.rois.type,
            "budgets": c.supervisor.redetect.budgets is not None,
        },
        **summarise(fw, bare, stages),
        "opencv": cv2.__version__,
        "numpy": np.__version__,
    }
    if note:
        report["bare_note"] = note
    return report


def bench_command(options: BenchOptions, as_json: bool = False) -> int:
    """``tauframe bench``: the report on stdout, as text or one JSON object."""
    from tauframe.extend import manager

    report = run_bench(options, manager.load_registry())
    if as_json:
        print(json.dumps(report))
        return 0
    out = sys.stdout
    p = report["pipeline"]
    out.write(
        f"tauframe bench {report['frame_size']}, {report['n_features']} features,"
        f" {report['n_frames']} frames, {report['threads']} thread(s):"
        f" {p['detector']}/{p['flow']}/{p['tau']}/{p['rois']}\n"
    )
    for label, key in (
        ("all frames", None),
        ("steady (LK only)", "steady"),
        ("re-detect", "redetect"),
    ):
        b = report if key is None else report[key]
        out.write(
            f"  {label:17s} {b['frames']:4d} frames  {b['ms_per_frame']} ms ({b['fps']} fps)"
            f"  bare {b['bare_ms_per_frame']} ms  overhead x{b['overhead_ratio']}\n"
        )
    out.write(f"  stages (ms): {report['stages']}\n  readings agree: {report['agree']}\n")
    if "bare_note" in report:
        out.write(f"  bare loop: {report['bare_note']}\n")
    return 0
