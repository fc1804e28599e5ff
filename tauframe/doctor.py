"""``tauframe doctor``: what this installation can do, and what is missing.

Everything that can hang or crash the interpreter — the EGL renderer (a broken GPU
driver can segfault or block in its initialisation) and the optional middleware
(rclpy sources a ROS installation, Ray starts slowly) — is tried in its own
subprocess with a timeout, all at once, so doctor always finishes and reports.
Missing optional parts are warnings (exit 0); the exit status is 1 only when a
part every run needs is missing or a plugin fails to load.
"""

from __future__ import annotations

import json
import platform as _platform
import subprocess
import sys
import time
from dataclasses import asdict, dataclass
from importlib import metadata
from typing import Any

#: module, distribution, what it is for; tauframe does not run without these
CORE = [
    ("numpy", "numpy", "arrays"),
    ("cv2", "opencv-python-headless", "OpenCV: features, flow, images"),
    ("pydantic", "pydantic", "config validation"),
    ("pluggy", "pluggy", "plugins"),
    ("yaml", "PyYAML", "config files"),
    ("rich", "rich", "tables and progress"),
]
#: module, distribution, what it adds, how to get it; probed in a subprocess each
OPTIONAL = [
    ("pybullet", "pybullet", "the pybullet simulator platform", "pip install pybullet"),
    ("matplotlib", "matplotlib", "run plots (trajectory.png, tau.png)", "pip install matplotlib"),
    ("cyclonedds", "cyclonedds", "ROS 2 over DDS without ROS", "pip install 'tauframe[ros]'"),
    ("rosbags", "rosbags", "rosbag2 replay and --record", "pip install 'tauframe[ros]'"),
    ("rclpy", None, "the rclpy backend (a sourced ROS 2)", "source /opt/ros/<distro>/setup.bash"),
    ("ray", "ray", "sweeps on a Ray cluster", "pip install ray"),
]
PROBE_TIMEOUT_S = 30.0

IMPORT_PROBE = """
import importlib, json, sys
module, dist = sys.argv[1], sys.argv[2]
m = importlib.import_module(module)
v = getattr(m, "__version__", None)
if dist != "-":
    from importlib import metadata
    try:
        v = metadata.version(dist)
    except metadata.PackageNotFoundError:
        pass
print(json.dumps({"version": None if v is None else str(v)}))
"""

EGL_PROBE = """
import json
from tauframe.errors import UserError
from tauframe.plugins.platforms.pybullet_sim.renderer import connect, quiet_fds
try:
    conn = connect("egl", False)
except UserError as exc:
    print(json.dumps({"error": str(exc)}))
    raise SystemExit(0)
p = conn.client
with quiet_fds():
    w, h, rgb, depth, seg = p.getCameraImage(32, 24, renderer=p.ER_BULLET_HARDWARE_OPENGL)
conn.close()
print(json.dumps({"note": conn.note, "size": [w, h]}))
"""


@dataclass
class Check:
    name: str
    status: str  # ok, warn or error
    version: str | None = None
    note: str = ""


def _version(dist: str) -> str | None:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return None


def _start(code: str, *args: str) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-c", code, *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        stdin=subprocess.DEVNULL,
        text=True,
    )


def _finish(proc: subprocess.Popen[str], deadline: float) -> tuple[dict[str, Any] | None, str]:
    """The probe's JSON answer, or None and why there is none."""
    try:
        out, err = proc.communicate(timeout=max(deadline - time.monotonic(), 0.1))
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        return None, "timed out (hung in its initialisation?)"
    lines = [ln for ln in out.splitlines() if ln.startswith("{")]
    if proc.returncode == 0 and lines:
        answer: dict[str, Any] = json.loads(lines[-1])
        return answer, ""
    if proc.returncode < 0:
        return None, f"crashed (signal {-proc.returncode})"
    last = [ln.strip() for ln in err.splitlines() if ln.strip()]
    return None, last[-1] if last else f"exit status {proc.returncode}"


def run_checks(timeout_s: float = PROBE_TIMEOUT_S) -> tuple[list[Check], list[dict[str, str]]]:
    """Every check and the registered stages; the probes run in parallel."""
    probes = {name: _start(IMPORT_PROBE, name, dist or "-") for name, dist, _, _ in OPTIONAL}
    egl = _start(EGL_PROBE)
    deadline = time.monotonic() + timeout_s
    checks = [_python()]
    from tauframe import __version__

    checks.append(Check("tauframe", "ok", __version__))
    for module, dist, what in CORE:
        found = _version(dist)
        checks.append(
            Check(module if module != "cv2" else "opencv", "ok" if found else "error", found, what)
        )
    for name, _, what, how in OPTIONAL:
        answer, why = _finish(probes[name], deadline)
        if answer is not None:
            checks.append(Check(name, "ok", answer.get("version"), what))
        else:
            checks.append(Check(name, "warn", None, f"{what}: not available ({why}); {how}"))
    answer, why = _finish(egl, deadline)
    if answer is not None and "error" not in answer:
        checks.append(Check("EGL renderer", "ok", None, str(answer.get("note", ""))))
    else:
        why = str(answer["error"]) if answer is not None else why
        checks.append(Check("EGL renderer", "warn", None, f"{why}; pybullet uses TinyRenderer"))
    plugins, problem = _plugins()
    if problem:
        checks.append(Check("plugins", "error", None, problem))
    else:
        kinds = sorted({p["kind"] for p in plugins})
        checks.append(Check("plugins", "ok", None, f"{len(plugins)} stages ({', '.join(kinds)})"))
    return checks, plugins


def _python() -> Check:
    v = sys.version_info
    status = "ok" if (3, 10) <= (v.major, v.minor) < (3, 12) else "warn"
    note = _platform.platform(terse=True)
    if status == "warn":
        note += "; tauframe supports CPython 3.10 and 3.11 (pybullet's wheels)"
    return Check("python", status, _platform.python_version(), note)


def _plugins() -> tuple[list[dict[str, str]], str]:
    from tauframe.errors import PluginError
    from tauframe.extend import manager
    from tauframe.io.console import stage_rows

    try:
        registry = manager.load_registry()
    except PluginError as exc:
        return [], str(exc)
    return stage_rows(registry), ""


def doctor_command(timeout_s: float = PROBE_TIMEOUT_S, as_json: bool = False) -> int:
    """``tauframe doctor``: 1 when a part every run needs is missing, else 0."""
    checks, plugins = run_checks(timeout_s)
    failed = any(c.status == "error" for c in checks)
    if as_json:
        report = {"ok": not failed, "checks": [asdict(c) for c in checks], "plugins": plugins}
        print(json.dumps(report, indent=2))
        return 1 if failed else 0
    from rich.table import Table

    from tauframe.io.console import console, stages_table

    style = {"ok": "green", "warn": "yellow", "error": "bold red"}
    table = Table(title="tauframe doctor")
    for col in ("component", "status", "version", "note"):
        table.add_column(col)
    for c in checks:
        table.add_row(c.name, f"[{style[c.status]}]{c.status}[/]", c.version or "-", c.note)
    out = console()
    out.print(table)
    if plugins:
        out.print(stages_table(plugins, "registered stages"))
    warnings = sum(c.status == "warn" for c in checks)
    if failed:
        out.print("[bold red]tauframe cannot run here: see the errors above[/]")
    elif warnings:
        out.print(f"{warnings} optional part(s) missing: tauframe runs without them")
    return 1 if failed else 0
