"""Run targets for the local executor's crash handling: a worker process that dies
the way a segfaulting simulator does (no exception, no result), picklable by
reference so spawn-started workers can import them."""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path
from typing import Any

from tauframe.experiments.executors import RunSpec


def run(spec: RunSpec, run_dir: str) -> dict[str, Any]:
    """``crash: always`` kills the worker every time; ``crash: once`` only on the
    first try (a marker file remembers it), like a segfault under load; ``crash:
    raise`` raises instead (a target's bug, not a dead worker)."""
    folder = Path(run_dir)
    folder.mkdir(parents=True, exist_ok=True)
    mode = spec.params.get("crash")
    marker = folder / "crashed-once"
    with (folder / "tries").open("a") as tries:  # one line per time the run started
        tries.write(f"{os.getpid()}\n")
    if mode == "raise":
        raise ValueError(f"{spec.name} raised")
    if mode == "always" or (mode == "once" and not marker.exists()):
        marker.write_text(str(os.getpid()))  # the process that died
        os.kill(os.getpid(), signal.SIGSEGV)
    time.sleep(float(spec.params.get("sleep", 0.0)))  # in flight while another dies
    (folder / "summary.json").write_text("{}")
    return {"status": "ok", "error": None, "wall_s": 0.0, "pid": os.getpid()}
