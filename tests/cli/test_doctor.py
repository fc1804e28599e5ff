"""`tauframe doctor`: versions, optional parts, the EGL probe, plugins; it always
finishes, whatever a probe does."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from importlib import metadata
from pathlib import Path

import pytest

from tauframe import __version__, doctor
from tauframe.cli import main
from tauframe.errors import PluginError
from tauframe.extend import manager

TAUFRAME = str(Path(sys.executable).with_name("tauframe"))
QUICK_EGL = 'print(\'{"note": "stub"}\')'  # where the real probe is not the point


@pytest.fixture(scope="module")
def report() -> dict[str, object]:
    done = subprocess.run(
        [TAUFRAME, "doctor", "--json"], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    parsed: dict[str, object] = json.loads(done.stdout)
    return parsed


def by_name(report: dict[str, object]) -> dict[str, dict[str, str]]:
    checks = report["checks"]
    assert isinstance(checks, list)
    return {c["name"]: c for c in checks}


def test_doctor_reports_the_installed_versions(report: dict[str, object]) -> None:
    checks = by_name(report)
    assert report["ok"] is True
    assert checks["python"]["version"] == ".".join(map(str, sys.version_info[:3]))
    assert checks["tauframe"]["version"] == __version__
    assert checks["numpy"]["version"] == metadata.version("numpy")
    assert checks["opencv"]["version"] == metadata.version("opencv-python-headless")
    assert checks["pybullet"]["version"] == metadata.version("pybullet")
    for name in ("cyclonedds", "rosbags", "rclpy", "ray", "EGL renderer"):
        assert checks[name]["status"] in ("ok", "warn"), name
    for name, dist in (("rosbags", "rosbags"), ("cyclonedds", "cyclonedds"), ("ray", "ray")):
        try:
            installed = metadata.version(dist)
        except metadata.PackageNotFoundError:
            assert checks[name]["status"] == "warn" and "pip install" in checks[name]["note"]
        else:
            assert checks[name] == {**checks[name], "status": "ok", "version": installed}


def test_doctor_lists_plugins_with_their_distribution(report: dict[str, object]) -> None:
    plugins = report["plugins"]
    assert isinstance(plugins, list)
    rows = {(p["kind"], p["name"]): p for p in plugins}
    assert rows[("detector", "orb")]["distribution"] == "tauframe"
    assert rows[("detector", "orb")]["plugin"] == "tauframe-orb"
    assert rows[("platform", "synthetic")]["version"] == __version__
    assert by_name(report)["plugins"]["note"].startswith(f"{len(plugins)} stages")


def test_doctor_egl_matches_what_the_platform_gets(report: dict[str, object]) -> None:
    from tauframe.plugins.platforms.pybullet_sim.renderer import connect

    conn = connect("auto", False)
    try:
        works = conn.renderer == "egl"
    finally:
        conn.close()
    assert (by_name(report)["EGL renderer"]["status"] == "ok") == works


def test_doctor_table_is_printed_and_exit_is_0(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["doctor"]) == 0
    out = capsys.readouterr().out
    for word in ("tauframe doctor", "opencv", "EGL renderer", "registered stages", "orb"):
        assert word in out


def test_doctor_survives_a_hanging_or_crashing_probe(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(doctor, "EGL_PROBE", "import time; time.sleep(60)")
    monkeypatch.setattr(
        doctor, "OPTIONAL", [("os", "-", "a crash", "nothing"), ("json", None, "fine", "-")]
    )
    monkeypatch.setattr(doctor, "IMPORT_PROBE", "import os, sys; os.kill(os.getpid(), 11)")
    started = time.monotonic()
    checks = {c.name: c for c in doctor.run_checks(timeout_s=1.5)[0]}
    assert time.monotonic() - started < 10
    assert checks["EGL renderer"].status == "warn"
    assert "timed out" in checks["EGL renderer"].note
    assert checks["os"].status == "warn" and "crashed (signal 11)" in checks["os"].note


def test_doctor_missing_optional_part_is_a_warning(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(
        doctor, "OPTIONAL", [("tauframe_no_such_module", None, "nothing", "pip install it")]
    )
    monkeypatch.setattr(doctor, "EGL_PROBE", QUICK_EGL)
    assert main(["doctor", "--json"]) == 0
    checks = by_name(json.loads(capsys.readouterr().out))
    missing = checks["tauframe_no_such_module"]
    assert missing["status"] == "warn"
    assert "No module named 'tauframe_no_such_module'" in missing["note"]
    assert missing["note"].endswith("pip install it")


def test_doctor_broken_plugin_is_an_error(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def broken() -> None:
        raise PluginError("plugin 'acme': register_detectors raised ValueError: boom")

    monkeypatch.setattr(manager, "load_registry", broken)
    monkeypatch.setattr(doctor, "OPTIONAL", [])
    monkeypatch.setattr(doctor, "EGL_PROBE", QUICK_EGL)
    assert main(["doctor", "--json"]) == 1
    report = json.loads(capsys.readouterr().out)
    assert report["ok"] is False
    assert by_name(report)["plugins"] == {
        "name": "plugins",
        "status": "error",
        "version": None,
        "note": "plugin 'acme': register_detectors raised ValueError: boom",
    }
