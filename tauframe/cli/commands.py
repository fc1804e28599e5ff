"""Implementations of the CLI subcommands (argument parsing is in cli.py)."""

from __future__ import annotations

import argparse
import json
import signal
import sys
from datetime import datetime, timezone
from pathlib import Path
from types import FrameType
from typing import Any

from tauframe.config.model import dump, json_schema, load
from tauframe.errors import UserError
from tauframe.extend.manager import build_plugin_manager
from tauframe.extend.registry import Registry, build_registry


def load_registry() -> Registry:
    return build_registry(build_plugin_manager())


def _console(stderr: bool = False) -> Any:
    """A rich console; off a terminal it is wide enough that tables do not wrap names,
    so the output of ``tauframe plugins`` can be read by grep."""
    from rich.console import Console

    stream = sys.stderr if stderr else sys.stdout
    return Console(stderr=stderr, width=None if stream.isatty() else 160)


def cmd_validate(args: argparse.Namespace) -> int:
    from tauframe.core.pipeline import Pipeline

    registry = load_registry()
    config = load(args.config, registry, args.sets)
    Pipeline.check_only(config, registry, args.config)
    if not args.quiet:
        sys.stdout.write(dump(config))
    return 0


def cmd_plugins(args: argparse.Namespace) -> int:
    from rich.table import Table

    table = Table(title="tauframe stages")
    for col in ("kind", "name", "distribution", "version", "plugin"):
        table.add_column(col)
    for s in load_registry():
        table.add_row(s.kind, s.name, s.distribution, s.version, s.plugin)
    _console().print(table)
    return 0


def cmd_schema(args: argparse.Namespace) -> int:
    print(json.dumps(json_schema(load_registry()), indent=2))
    return 0


def run_dir(out: str | None, config_path: Path, force: bool) -> Path:
    """The run directory, checked but not created: ``--out`` or a fresh
    ``runs/<UTC time>-<config stem>`` (suffixed when two runs start in one second)."""
    if out is None:
        stamp = datetime.now(timezone.utc).strftime("%Y%m%dT%H%M%SZ")
        base = Path("runs") / f"{stamp}-{config_path.stem}"
        path, n = base, 1
        while path.exists():
            path, n = base.with_name(f"{base.name}-{n}"), n + 1
        return path
    path = Path(out)
    if path.exists() and not path.is_dir():
        raise UserError(f"--out {path}: exists and is not a directory")
    if path.is_dir() and any(path.iterdir()) and not force:
        raise UserError(f"--out {path}: directory is not empty (use --force to write into it)")
    return path


def raise_interrupt(signum: int, frame: FrameType | None) -> None:
    """SIGTERM handler: end a run the way Ctrl-C does, so the same cleanup runs."""
    raise KeyboardInterrupt


def cmd_run(args: argparse.Namespace) -> int:
    from tauframe.core.pipeline import Pipeline
    from tauframe.io.runlog import RunLog

    registry = load_registry()
    config_path = Path(args.config)
    sets = list(args.sets)
    if args.max_frames is not None:
        if args.max_frames <= 0:
            raise UserError(f"--max-frames: must be > 0 (got {args.max_frames})")
        # part of the saved config, so config.yaml alone reproduces the run
        sets.append(f"run.max_frames={args.max_frames}")
    config: Any = load(config_path, registry, sets)
    out = run_dir(args.out, config_path, args.force)
    video = None
    if getattr(args, "video", None):  # checked before anything is written
        from tauframe.io.video import VideoWriter

        video = VideoWriter(args.video)
    pipeline = Pipeline(config, registry, str(config_path))
    recorder = None
    if args.record:  # checked (and opened) before the run directory is written
        from tauframe.io.record import Recorder

        recorder = Recorder(args.record)
    log = RunLog(out, dump(config), config.rois, config.run.flush_s)
    sinks: list[Any] = [log] if recorder is None else [log, recorder]
    if video is not None:
        sinks.append(video)
    max_frames = config.run.max_frames
    total = getattr(pipeline.platform, "total_frames", None)
    if max_frames is not None and total is not None:
        total = min(total, max_frames)
    interrupted = False
    error: str | None = None
    previous = signal.signal(signal.SIGTERM, raise_interrupt)
    show = not args.quiet and sys.stderr.isatty()

    def listener(result: Any) -> None:
        for sink in sinks:
            sink(result)

    try:
        if show:
            from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

            columns = (
                TextColumn("[bold]{task.description}"),
                BarColumn(),
                TextColumn("{task.completed}/{task.total} frames"),
                TimeElapsedColumn(),
            )
            with Progress(*columns, console=_console(stderr=True), transient=True) as bar:
                task = bar.add_task(config_path.stem, total=total)
                sinks.append(lambda _result: bar.advance(task))
                pipeline.run(listener, max_frames)
        else:
            pipeline.run(listener, max_frames)
    except KeyboardInterrupt:
        interrupted = True
    except Exception as exc:
        error = f"{type(exc).__name__}: {exc}"
        raise
    finally:
        signal.signal(signal.SIGTERM, previous)
        if recorder is not None:
            recorder.close()
        if video is not None:
            video.close()
        summary = log.close(
            dict(pipeline.platform.facts()),
            dict(pipeline.platform.metrics()),
            config.seed,
            interrupted,
            error,
        )
    if args.plots and summary["frames"] > 0:
        from tauframe.analysis.plots import plot_run

        plot_run(out)
    if not args.quiet:
        _print_summary(summary, out)
    return 130 if interrupted else 0


def _print_summary(summary: dict[str, Any], out: Path) -> None:
    from rich.table import Table

    table = Table(title=f"run {out}", show_header=False)
    keys = (
        "frames",
        "wall_time_s",
        "perception_ms_median",
        "tau_rel_error_median",
        "law_counts",
        "interrupted",
    )
    for key in keys:
        if summary.get(key) is not None:
            table.add_row(key, str(summary[key]))
    for key, value in summary.items():
        if key not in keys and value is not None and not isinstance(value, dict | list):
            table.add_row(key, str(value))
    _console().print(table)
