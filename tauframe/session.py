"""One run, from its first written file to its summary: the run lifecycle.

``tauframe run``, every run of a sweep (:mod:`tauframe.experiments.executors`) and
the benchmarks write the same run directory (config.yaml, frames.csv,
summary.json), and a run must end the same way whatever stops it — the platform
ending, ``--max-frames``, Ctrl-C, SIGTERM or a bug in a stage: frames.csv flushed,
summary.json written with ``interrupted`` and ``error``, extra sinks (a bag, a
video) closed. :func:`run_session` is that lifecycle, once. :func:`run_config` is
the rest of ``tauframe run``: the run directory, ``--record``/``--video``, the
progress bar, the plots and the summary table.

Nothing heavy is imported at module level: the sweep's workers import this before
they set their thread limits.
"""

from __future__ import annotations

import signal
import sys
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from types import FrameType
from typing import TYPE_CHECKING, Any

from tauframe.errors import UserError

if TYPE_CHECKING:
    from tauframe.core.pipeline import Pipeline

#: what a run feeds each frame to; one with a ``close()`` is closed when the run ends
Sink = Callable[[Any], None]


def raise_interrupt(signum: int, frame: FrameType | None) -> None:
    """SIGTERM handler: end a run the way Ctrl-C does, so the same cleanup runs."""
    raise KeyboardInterrupt


@contextmanager
def sigterm_as_interrupt() -> Iterator[None]:
    """SIGTERM raises KeyboardInterrupt while inside (``tauframe run``, sim-bridge)."""
    previous = signal.signal(signal.SIGTERM, raise_interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def run_session(
    pipeline: Pipeline,
    out: Path,
    config_yaml: str,
    *,
    sinks: Sequence[Sink] = (),
    progress: str | None = None,
    keep_errors: bool = False,
    handle_sigterm: bool = False,
    label: str = "run directory",
) -> dict[str, Any]:
    """Run a built :class:`~tauframe.core.pipeline.Pipeline` into the run directory
    ``out`` and return its summary (what summary.json holds).

    The pipeline is built by the caller, before anything is written, so a run that
    cannot start leaves no directory behind. Each frame goes to the run log, then to
    ``sinks`` in order. An interrupt (Ctrl-C; SIGTERM too with ``handle_sigterm``)
    ends the run as ``interrupted``. A failure is recorded in the summary and raised,
    or, with ``keep_errors``, written to ``error.txt`` and only recorded, so that a
    sweep's other runs go on. ``progress`` labels a progress bar drawn on stderr.
    ``label`` names ``out`` in the one-line error when it cannot be written.
    """
    import traceback
    from contextlib import ExitStack

    from tauframe.io.runlog import RunLog
    from tauframe.io.writable import writing

    config = pipeline.config
    with writing(label, out):  # /proc, a file in the way, read-only, immutable
        log = RunLog(out, config_yaml, config.rois, config.run.flush_s)
    every: list[Sink] = [log, *sinks]
    max_frames = config.run.max_frames
    interrupted, error, stage = False, None, None

    def listener(result: Any) -> None:
        for sink in every:
            sink(result)

    try:
        with ExitStack() as stack:
            if handle_sigterm:
                stack.enter_context(sigterm_as_interrupt())
            if progress is not None:
                every.append(_progress_bar(stack, progress, pipeline.platform, max_frames))
            pipeline.run(listener, max_frames)
    except KeyboardInterrupt:
        interrupted = True
    except Exception as exc:
        error = f"{type(exc).__name__}: {exc}"
        stage = None if isinstance(exc, UserError) else stage_of(exc, pipeline)
        if stage is not None:  # a bug in a plugin's stage: the CLI and the summary name it
            exc.tauframe_stage = stage  # type: ignore[attr-defined]
        if not keep_errors:
            raise
        (out / "error.txt").write_text(traceback.format_exc())
    finally:
        for sink in sinks:
            close = getattr(sink, "close", None)
            if close is not None:
                close()
        facts, metrics = dict(pipeline.platform.facts()), dict(pipeline.platform.metrics())
        summary: dict[str, Any] = log.close(
            facts, metrics, config.seed, interrupted, error, error_stage=stage
        )
    return summary


def stage_of(exc: BaseException, pipeline: Pipeline) -> str | None:
    """The stage an exception came from: the innermost frame of its traceback that is
    a method of a registered stage class or in the module defining one, as
    ``<kind> '<name>' of <distribution> <version> (plugin '<plugin>')``."""
    infos = list(pipeline.registry)
    found = None
    tb = exc.__traceback__
    while tb is not None:
        frame = tb.tb_frame
        owner = frame.f_locals.get("self")
        module = frame.f_globals.get("__name__")
        for info in infos:
            if isinstance(owner, info.cls) or module == info.cls.__module__:
                found = info
                break
        tb = tb.tb_next
    return None if found is None else f"{found.kind} {found.name!r} of {found.provider}"


def _progress_bar(stack: Any, label: str, platform: Any, max_frames: int | None) -> Sink:
    """A transient bar on stderr (entered on ``stack``); returns the sink advancing it."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    from tauframe.io.console import console

    total = getattr(platform, "total_frames", None)
    if max_frames is not None and total is not None:
        total = min(total, max_frames)
    columns = (
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        TextColumn("{task.completed}/{task.total} frames"),
        TimeElapsedColumn(),
    )
    bar = stack.enter_context(Progress(*columns, console=console(stderr=True), transient=True))
    task = bar.add_task(label, total=total)
    return lambda _result: bar.advance(task)


# --- tauframe run ------------------------------------------------------------------------


@dataclass(frozen=True)
class RunOptions:
    """``tauframe run``'s options besides the config and its overrides."""

    out: Path | None = None
    force: bool = False
    max_frames: int | None = None
    quiet: bool = False
    plots: bool = True
    record: Path | None = None
    video: Path | None = None


def run_dir(out: Path | None, config_path: Path, force: bool) -> Path:
    """The run directory, checked but not created: ``--out`` or a fresh
    ``runs/<UTC time>-<config stem>`` (suffixed when two runs start in one second)."""
    if out is None:
        stamp = datetime.now(timezone.utc).strftime("%Y%m%dT%H%M%SZ")
        base = Path("runs") / f"{stamp}-{config_path.stem}"
        path, n = base, 1
        while path.exists():
            path, n = base.with_name(f"{base.name}-{n}"), n + 1
        return path
    path = out
    if path.exists() and not path.is_dir():
        raise UserError(f"--out {path}: exists and is not a directory")
    if path.is_dir() and any(path.iterdir()) and not force:
        raise UserError(f"--out {path}: directory is not empty (use --force to write into it)")
    return path


def run_config(config_path: Path, sets: Sequence[str], options: RunOptions) -> int:
    """``tauframe run``: the exit status, 130 when interrupted."""
    from tauframe.config.model import dump, load
    from tauframe.core.pipeline import Pipeline
    from tauframe.extend import manager

    registry = manager.load_registry()
    overrides = list(sets)
    if options.max_frames is not None:
        if options.max_frames <= 0:
            raise UserError(f"--max-frames: must be > 0 (got {options.max_frames})")
        # part of the saved config, so config.yaml alone reproduces the run
        overrides.append(f"run.max_frames={options.max_frames}")
    config = load(config_path, registry, overrides)
    out = run_dir(options.out, config_path, options.force)
    sinks: list[Sink] = []
    video = None
    if options.video is not None:  # checked before anything is written
        from tauframe.io.video import VideoWriter

        video = VideoWriter(options.video, force=options.force)
    pipeline = Pipeline(config, registry, str(config_path))
    if options.record is not None:  # checked (and opened) before the run directory is written
        from tauframe.io.record import Recorder

        sinks.append(Recorder(options.record))
    if video is not None:
        sinks.append(video)
    show = not options.quiet and sys.stderr.isatty()
    summary = run_session(
        pipeline,
        out,
        dump(config),
        sinks=sinks,
        progress=config_path.stem if show else None,
        handle_sigterm=True,
        label="run directory" if options.out is None else "--out",
    )
    if options.plots and summary["frames"] > 0:
        from tauframe.analysis.plots import plot_run
        from tauframe.io.runlog import update_summary

        try:
            plot_run(out)
        except KeyboardInterrupt:  # the run is whole; only its plots are not
            update_summary(out, plots_interrupted=True)
            print(
                f"tauframe: interrupted while plotting; the run is complete, the plots are"
                f" not (summary.json: plots_interrupted); `tauframe report {out}` draws them",
                file=sys.stderr,
            )
            return 130
    if not options.quiet:
        print_summary(summary, out)
    return 130 if summary["interrupted"] else 0


def print_summary(summary: dict[str, Any], out: Path) -> None:
    """The summary table ``tauframe run`` prints at the end (stdout)."""
    from rich.table import Table

    from tauframe.io.console import console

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
    console().print(table)
