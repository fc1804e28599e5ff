"""The run directory: resolved config, frames.csv, summary.json.

Durable against every way a run can end. frames.csv gets whole rows only, each
flush one ``write`` of complete lines straight to the OS, and no row waits longer
than ``flush_s`` (default 1 s) to be written: a background thread flushes rows
that no later frame came to push out (a stalled camera, a slow platform). So a
SIGKILL leaves valid CSV holding every row older than ``flush_s``. Lines end in
``\n`` (the csv module's default is ``\r\n``, which awk, cut and diff show as a
stray ``\r`` in the last column). summary.json is
written on every other way out (an interrupt included) and, like config.yaml,
atomically: a file is either absent or complete, never half written.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import platform as _platform
import threading
import time
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from tauframe import __version__
from tauframe.config.settings import RoiStatistics
from tauframe.core.pipeline import FrameResult
from tauframe.core.roistats import truth_rois


def _fmt(value: float | None, digits: int = 5) -> str:
    if value is None or not math.isfinite(value):
        return ""
    return f"{value + 0.0:.{digits}g}"  # + 0.0: no "-0" in the file


def true_tau(result: FrameResult) -> np.ndarray | None:
    """Per-feature true tau = Z / v_forward where the platform gave depth and speed."""
    truth = result.frame.truth
    if truth is None or truth.depth is None or not truth.v_forward:
        return None
    pts = result.tau.points
    h, w = truth.depth.shape[:2]
    xi = np.clip(np.round(pts[:, 0]).astype(int), 0, w - 1)
    yi = np.clip(np.round(pts[:, 1]).astype(int), 0, h - 1)
    tau: np.ndarray = truth.depth[yi, xi] / truth.v_forward
    return tau


class RunLog:
    """A listener for :meth:`Pipeline.run` that writes the run directory.

    Rows are buffered here and written whole at each flush, so a killed run leaves
    only complete lines. The header is the first row's columns; a column that first
    appears later (truth that starts mid-run) rewrites the file with a wider header
    rather than being dropped. A lock serialises the pipeline's thread and the
    flusher's.
    """

    def __init__(self, out: Path, config_yaml: str, stats: RoiStatistics, flush_s: float = 1.0):
        self.out = out
        self.stats = stats
        self.flush_s = flush_s
        out.mkdir(parents=True, exist_ok=True)
        write_atomic(out / "config.yaml", config_yaml)
        self._path = out / "frames.csv"
        self._fd = os.open(self._path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        self._columns: list[str] = []
        self._known: set[str] = set()  # the columns, for the per-frame membership test
        self._header = False  # written to the file yet
        self._pending: list[dict[str, str]] = []
        self._oldest = math.inf  # monotonic time of the oldest pending row
        self._last_flush = -math.inf
        self._lock = threading.Lock()
        self._closed = threading.Event()
        self._done = False  # frames.csv closed for good
        self._started = time.perf_counter()
        self.frames = 0
        self.perception_ms: list[float] = []
        self.laws: Counter[str] = Counter()
        self.envs: Counter[str] = Counter()
        self.phases: Counter[str] = Counter()
        self.rel_errors: list[float] = []
        self.camera: dict[str, float] | None = None  # the intrinsics the pipeline used
        self._flusher = threading.Thread(target=self._flush_late, name="tauframe-runlog")
        self._flusher.daemon = True
        self._flusher.start()

    def __call__(self, r: FrameResult) -> None:
        row = self._row(r)
        with self._lock:
            # due before a widening rewrite, which resets the flush clock
            due = time.monotonic() - self._last_flush >= self.flush_s
            new = [c for c in row if c not in self._known]
            if new and self._columns:
                self._widen(new)
            elif new:
                self._columns = list(row)
                self._known = set(row)
            if not self._pending:
                self._oldest = time.monotonic()
            self._pending.append(row)
            if due or time.monotonic() - self._last_flush >= self.flush_s:
                self._flush()
        self.frames += 1
        if self.camera is None:
            k = r.frame.camera
            self.camera = {"fx": k.fx, "fy": k.fy, "cx": k.cx, "cy": k.cy}
            self.camera.update(width=k.width, height=k.height)
        self.perception_ms.append(r.perception_ms)
        self.laws[r.decision.command.law] += 1
        self.envs[r.decision.env] += 1
        self.phases[r.decision.command.phase] += 1

    def flush(self) -> None:
        """Write the buffered rows and hand them to the OS."""
        with self._lock:
            self._flush()

    def _flush(self) -> None:
        buf = io.StringIO()
        writer = csv.DictWriter(buf, self._columns, restval="", lineterminator="\n")
        if not self._header and self._columns:
            writer.writeheader()
            self._header = True
        writer.writerows(self._pending)
        self._pending.clear()
        self._oldest = math.inf
        _write_all(self._fd, buf.getvalue().encode())
        self._last_flush = time.monotonic()

    def _flush_late(self) -> None:
        """Rows no later frame came to flush: written once they are ``flush_s`` old
        (checked four times per interval, so none waits longer than that)."""
        period = self.flush_s / 4
        while not self._closed.wait(period):
            with self._lock:
                if self._pending and time.monotonic() - self._oldest >= self.flush_s - period:
                    self._flush()

    def _widen(self, new: list[str]) -> None:
        self._flush()
        os.close(self._fd)
        self._fd = -1  # an interrupt from here to the reopen: close() reopens
        with self._path.open(newline="") as fh:
            rows = list(csv.DictReader(fh))
        self._columns += new
        self._known.update(new)
        buf = io.StringIO()
        writer = csv.DictWriter(buf, self._columns, restval="", lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
        write_atomic(self._path, buf.getvalue())
        self._fd = os.open(self._path, os.O_WRONLY | os.O_APPEND)

    def _row(self, r: FrameResult) -> dict[str, str]:
        cmd = r.decision.command
        row = {
            "frame": str(r.frame.index),
            # exact, not 6 decimals: a replay (tauframe resupervise) must see the sense/act
            # boundaries the run saw (t = 6.9 written for 207/30 started an act phase early)
            "t": repr(float(r.frame.t)),
            "n_tracks": str(r.n_tracks),
            "n_flow": str(len(r.flow)),
            "n_tau": str(len(r.tau)),
            "n_dropped": str(r.tau.n_dropped),
            "n_rejected": str(r.tau.n_rejected),
            "redetected": str(int(r.redetected)),
            "phase": cmd.phase,
            "env": r.decision.env,
            "law": cmd.law,
            "v": _fmt(cmd.v),
            "u": _fmt(cmd.u),
            "perception_ms": f"{r.perception_ms:.3f}",
        }
        for name, reading in r.readings.items():
            row[f"tau_{name}"] = _fmt(reading.value)
            row[f"n_{name}"] = str(reading.count)
            # the plane fit (tauframe.core.wallfit); the columns from the first row on
            wall = reading.wall
            row[f"wall_a_{name}"] = _fmt(None if wall is None else wall.a)
            row[f"wall_b_{name}"] = _fmt(None if wall is None else wall.b)
            row[f"wall_x_{name}"] = _fmt(None if wall is None else wall.x)
        motion = r.frame.motion
        if motion is not None:  # what the supervisor measured: a replay feeds it back
            if motion.yaw_rate is not None:
                row["yaw_rate"] = _fmt(motion.yaw_rate, 12)
            if motion.heading is not None:
                row["odom_heading"] = _fmt(motion.heading, 12)
        truth = r.frame.truth
        if truth is not None and truth.x is not None:
            row["x"] = _fmt(truth.x, 7)
            row["y"] = _fmt(truth.y, 7)
            row["yaw"] = _fmt(truth.yaw, 7)
        pan = getattr(truth, "pan", None)
        if pan is not None:  # a simulated pan joint (docs/gaze.md)
            row["pan"] = _fmt(pan, 7)
            row["pan_rate"] = _fmt(getattr(truth, "pan_rate", None), 7)
        if r.gaze is not None:
            row["gaze"] = r.gaze.mode
            row["gaze_rate"] = _fmt(r.gaze.rate, 7)
            row["gaze_discard"] = str(int(r.gaze.discard))
        if truth is not None and truth.depth is not None:
            # the columns exist whenever depth does; empty while the speed is zero
            row.update({f"tau_true_{name}": "" for name in r.readings})
        tt = true_tau(r)
        if tt is not None:
            for name, value in truth_rois(r.tau.points, tt, r.regions, self.stats).items():
                row[f"tau_true_{name}"] = _fmt(value)
            # only the features a reading was made of: those in ROIs that read a tau
            # (a frame with no reading steered nothing; a featureless wall's few stray
            # features read 1940 % in the median of all features)
            ok = np.isfinite(tt) & (tt > 0) & self._read_mask(r)
            if ok.any():
                rel = np.abs(r.tau.tau[ok] / tt[ok] - 1.0)
                self.rel_errors.append(float(np.median(rel)))
        return row

    @staticmethod
    def _read_mask(r: FrameResult) -> np.ndarray:
        """Features inside some region whose reading has a value."""
        mask = np.zeros(len(r.tau), bool)
        for roi in r.regions:
            reading = r.readings.get(roi.name)
            if reading is not None and reading.value is not None:
                mask |= roi.contains(r.tau.points)
        return mask

    def close(
        self,
        facts: dict[str, Any],
        metrics: dict[str, Any],
        seed: int,
        interrupted: bool = False,
        error: str | None = None,
        error_stage: str | None = None,
    ) -> dict[str, Any]:
        """Flush frames.csv and write summary.json; the platform's metrics are added
        at the top level, except where a name is taken (then ``platform_<name>``).
        ``error_stage`` names the plugin stage a failure was raised in."""
        self._closed.set()
        self._flusher.join()
        with self._lock:
            if not self._done:
                if self._fd < 0:
                    self._fd = os.open(self._path, os.O_WRONLY | os.O_APPEND)
                self._flush()
                os.fsync(self._fd)
                os.close(self._fd)
                self._fd, self._done = -1, True
        import cv2

        summary: dict[str, Any] = {
            "frames": self.frames,
            "interrupted": interrupted,
            "error": error,
            "error_stage": error_stage,
            "wall_time_s": round(time.perf_counter() - self._started, 4),
            "perception_ms_median": (
                round(float(np.median(self.perception_ms)), 4) if self.perception_ms else None
            ),
            "law_counts": dict(self.laws),
            "env_counts": dict(self.envs),
            "phase_counts": dict(self.phases),
            "tau_rel_error_median": (
                round(float(np.median(self.rel_errors)), 5) if self.rel_errors else None
            ),
            "seed": seed,
            # the intrinsics of the first frame, whatever their source (config,
            # calib.txt, camera_info, field of view): what every tau was computed with
            "camera": self.camera,
            "versions": {
                "tauframe": __version__,
                "opencv": cv2.__version__,
                "numpy": np.__version__,
                "python": _platform.python_version(),
            },
            "platform": facts,
        }
        for key, value in metrics.items():
            summary[f"platform_{key}" if key in summary else key] = value
        text = json.dumps(summary, indent=2, default=_json_default)
        write_atomic(self.out / "summary.json", text + "\n")
        return summary


def update_summary(out: Path, **fields: Any) -> dict[str, Any]:
    """Add ``fields`` to a written summary.json (atomically): what happened after the
    run, such as ``plots_interrupted`` (Ctrl-C while ``tauframe run`` drew its PNGs)."""
    path = out / "summary.json"
    summary: dict[str, Any] = json.loads(path.read_text())
    summary.update(fields)
    write_atomic(path, json.dumps(summary, indent=2, default=_json_default) + "\n")
    return summary


def write_atomic(path: Path, text: str) -> None:
    """Write a whole file or nothing: a temporary file, synced, renamed over ``path``."""
    tmp = path.with_name(f".{path.name}.tmp")
    with tmp.open("w", newline="") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def _write_all(fd: int, data: bytes) -> None:
    """One ``write`` for the whole chunk (regular files take it whole; loop if not)."""
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view) :]


def _json_default(value: Any) -> Any:
    """numpy scalars and arrays as JSON numbers and lists, anything else as text."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return str(value)
