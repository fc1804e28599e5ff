"""The tauframe command: verbs, exit statuses (0 ok, 2 user error, 1 internal), run dirs."""

from __future__ import annotations

import argparse
import csv
import importlib
import json
import os
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
import yaml
from support.distributions import fake_distribution

from tauframe import __version__
from tauframe.cli import main
from tauframe.config.model import load
from tauframe.extend import manager
from tauframe.extend.hookspecs import hookimpl
from tauframe.extend.manager import build_plugin_manager
from tauframe.extend.registry import Registry, build_registry

ROOT = Path(__file__).resolve().parents[2]
TAUFRAME = Path(sys.executable).with_name("tauframe")

SMALL = """\
version: 1
platform: {type: synthetic, frames: 6, width: 160, height: 120, fps: 30}
supervisor:
  redetect: {max_features: 100, min_tracks: 30}
"""


def cli(*args: str, cwd: Path = ROOT, env: dict[str, str] | None = None) -> Any:
    return subprocess.run(
        [str(TAUFRAME), *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, **(env or {})},
    )


def write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


@pytest.fixture
def small(tmp_path: Path) -> Path:
    return write(tmp_path / "small.yaml", SMALL)


@pytest.fixture
def orbb(tmp_path: Path) -> Path:
    return write(tmp_path / "orbb.yaml", SMALL + "detector: {type: orbb}\n")


def test_cli_validate_prints_the_resolved_config(small: Path) -> None:
    done = cli("validate", str(small), "--set", "platform.frames=7")
    assert done.returncode == 0, done.stderr
    resolved = yaml.safe_load(done.stdout)
    assert resolved["platform"]["frames"] == 7
    assert resolved["detector"]["type"] == "orb"  # defaults are filled in
    assert "min_ratio" in resolved["supervisor"]["redetect"]


def test_cli_validate_unknown_type_exits_2_with_one_line(orbb: Path) -> None:
    done = cli("validate", str(orbb))
    assert done.returncode == 2
    assert done.stdout == ""
    (line,) = done.stderr.splitlines()
    assert line.startswith(f"tauframe: error: {orbb}:5: detector.type: unknown type 'orbb'")
    assert "did you mean 'orb'?" in line


class DensePlugin:
    """A throwaway second detector, so the detector section is a discriminated union."""

    @hookimpl
    def register_detectors(self, register: Any) -> None:
        orb = importlib.import_module("tauframe.plugins.detectors.orb")
        register(type("Dense", (orb.OrbDetector,), {"name": "dense"}))


def single_detector_registry() -> Registry:
    pm = build_plugin_manager(autoload=False, plugins=[])
    for name, module in [
        ("o", "detectors.orb"),
        ("p", "flow.pyrlk"),
        ("m", "tau.magnitude"),
        ("r", "rois.paper5"),
        ("c", "controllers.tau_balancing"),
        ("s", "platforms.synthetic"),
    ]:
        pm.register(importlib.import_module(f"tauframe.plugins.{module}"), name=name)
    return build_registry(pm)


@pytest.mark.parametrize("detectors", ["one", "several"])
def test_cli_main_unknown_type_suggests_with_one_or_several_detectors(
    detectors: str, orbb: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    if detectors == "one":
        registry = single_detector_registry()
    else:
        registry = build_registry(build_plugin_manager(plugins=[("acme-dense", DensePlugin())]))
    assert (len(registry.names("detector")) > 1) == (detectors == "several")
    monkeypatch.setattr(manager, "load_registry", lambda: registry)
    assert main(["validate", str(orbb)]) == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert "detector.type: unknown type 'orbb'; did you mean 'orb'?" in line


def test_cli_missing_config_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["validate", str(tmp_path / "nope.yaml")]) == 2
    assert (
        capsys.readouterr().err
        == f"tauframe: error: {tmp_path / 'nope.yaml'}: no such config file\n"
    )


def test_cli_usage_error_exits_2() -> None:
    done = cli("run")
    assert done.returncode == 2
    assert "usage:" in done.stderr


def test_cli_bad_data_exits_2_without_traceback(tmp_path: Path) -> None:
    cfg = write(tmp_path / "r.yaml", f"platform: {{type: replay, path: {tmp_path / 'none'}}}\n")
    done = cli("run", str(cfg), "--out", str(tmp_path / "out"))
    assert done.returncode == 2
    assert (
        done.stderr
        == f"tauframe: error: platform.path: {tmp_path / 'none'}: no such file or directory\n"
    )
    assert not (tmp_path / "out").exists()  # nothing is written for a run that cannot start


def fake_plugin_distribution(where: Path, module: str, source: str) -> dict[str, str]:
    """A plugin module with its dist-info on a PYTHONPATH folder: installed, as far as
    the subprocess's importlib.metadata can tell, without pip."""
    (where / f"{module}.py").write_text(source)
    name = module.replace("_", "-")
    fake_distribution(where, name, {name: module})
    return {"PYTHONPATH": str(where)}


CRASHING = """
from tauframe.extend.hookspecs import hookimpl
from tauframe.plugins.platforms.synthetic import SyntheticPlatform

class Crashing(SyntheticPlatform):
    name = "crashing"

    def frames(self):
        raise RuntimeError("a bug in the plugin")

@hookimpl
def register_platforms(register):
    register(Crashing)
"""


def test_cli_internal_error_exits_1_with_traceback(tmp_path: Path) -> None:
    env = fake_plugin_distribution(tmp_path, "acme_crashing", CRASHING)
    cfg = write(tmp_path / "c.yaml", "platform: {type: crashing, frames: 3}\n")
    done = cli("run", str(cfg), "--out", str(tmp_path / "out"), "--quiet", env=env)
    assert done.returncode == 1
    assert "Traceback" in done.stderr
    assert "RuntimeError: a bug in the plugin" in done.stderr
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["error"] == "RuntimeError: a bug in the plugin"


def test_cli_broken_plugin_exits_1_naming_it(tmp_path: Path) -> None:
    env = fake_plugin_distribution(tmp_path, "acme_broken", "import acme_missing_dependency\n")
    done = cli("plugins", env=env)
    assert done.returncode == 1
    (line,) = done.stderr.splitlines()
    assert line.startswith("tauframe: plugin error: entry point 'acme-broken' (acme_broken)")
    assert "ModuleNotFoundError" in line
    skipped = cli("plugins", env={**env, "TAUFRAME_DISABLE_PLUGINS": "acme-broken"})
    assert skipped.returncode == 0


def test_cli_run_writes_the_run_directory(
    small: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], registry: Registry
) -> None:
    out = tmp_path / "run"
    assert main(["run", str(small), "--out", str(out), "--set", "seed=4"]) == 0
    assert sorted(p.name for p in out.iterdir()) == [
        "commands.png",
        "config.yaml",
        "frames.csv",
        "summary.json",
        "tau.png",
        "trajectory.png",
    ]
    again = tmp_path / "again"
    assert main(["run", str(small), "--out", str(again), "--no-plots", "--quiet"]) == 0
    assert sorted(p.name for p in again.iterdir()) == ["config.yaml", "frames.csv", "summary.json"]
    with (out / "frames.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert [r["frame"] for r in rows] == [str(i) for i in range(6)]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["frames"] == 6
    assert summary["seed"] == 4
    saved = load(out / "config.yaml", registry)
    assert saved == load(small, registry, ["seed=4"])
    printed = capsys.readouterr().out
    assert "frames" in printed and "law_counts" in printed  # the summary table


def test_cli_run_shows_a_progress_bar_on_a_terminal(small: Path, tmp_path: Path) -> None:
    pty = pytest.importorskip("pty")
    leader, follower = pty.openpty()
    try:
        done = subprocess.run(
            [str(TAUFRAME), "run", str(small), "--out", str(tmp_path / "tty")],
            stdin=follower,
            stdout=subprocess.PIPE,
            stderr=follower,
            timeout=120,
            env={**os.environ, "COLUMNS": "100", "TERM": "xterm"},
        )
        os.close(follower)
        follower = -1
        shown = b""
        while chunk := _read_available(leader):
            shown += chunk
    finally:
        if follower >= 0:
            os.close(follower)
        os.close(leader)
    assert done.returncode == 0
    assert b"6/6 frames" in shown  # the bar, drawn on the terminal (stderr)
    assert b"law_counts" in done.stdout  # the summary table, on stdout


def _read_available(fd: int) -> bytes:
    import select

    if not select.select([fd], [], [], 0.5)[0]:
        return b""
    try:
        return os.read(fd, 65536)
    except OSError:  # the terminal closed
        return b""


def test_cli_run_quiet_prints_nothing(
    small: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["run", str(small), "--out", str(tmp_path / "q"), "--quiet"]) == 0
    assert capsys.readouterr() == ("", "")


def test_cli_run_max_frames_is_recorded_in_the_saved_config(small: Path, tmp_path: Path) -> None:
    out = tmp_path / "m"
    assert main(["run", str(small), "--out", str(out), "--max-frames", "3", "--quiet"]) == 0
    assert yaml.safe_load((out / "config.yaml").read_text())["run"]["max_frames"] == 3
    assert len((out / "frames.csv").read_text().splitlines()) == 1 + 3
    assert main(["run", str(small), "--out", str(out), "--max-frames", "0", "--force"]) == 2


def test_cli_run_refuses_a_non_empty_out_unless_forced(
    small: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "busy"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    assert main(["run", str(small), "--out", str(out), "--quiet"]) == 2
    assert "directory is not empty (use --force" in capsys.readouterr().err
    assert not (out / "frames.csv").exists()
    assert main(["run", str(small), "--out", str(out), "--quiet", "--force"]) == 0
    assert (out / "frames.csv").exists() and (out / "notes.txt").exists()
    assert main(["run", str(small), "--out", str(out / "notes.txt"), "--quiet"]) == 2


def test_cli_run_default_out_is_timestamped_under_runs(
    small: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["run", str(small), "--quiet", "--max-frames", "2"]) == 0
    assert main(["run", str(small), "--quiet", "--max-frames", "2"]) == 0
    made = sorted(p.name for p in (tmp_path / "runs").iterdir())
    assert len(made) == 2  # two runs in one second do not collide
    for name in made:
        assert re.fullmatch(r"\d{8}T\d{6}Z-small(-\d+)?", name), name


def test_cli_plugins_lists_kind_name_distribution_version() -> None:
    done = cli("plugins")
    assert done.returncode == 0, done.stderr
    rows = [re.split(r"\s*[│|]\s*", line.strip(" │|")) for line in done.stdout.splitlines()]
    assert ["detector", "orb", "tauframe", __version__, "tauframe-orb"] in rows
    assert ["platform", "replay", "tauframe", __version__, "tauframe-replay"] in rows


def test_cli_schema_prints_the_json_schema(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["schema"]) == 0
    schema = json.loads(capsys.readouterr().out)
    assert schema["title"] == "Pipeline"
    assert "platform" in schema["required"]


HEAVY = ("cv2", "numpy", "pydantic")

LIGHT_PROBE = """
import sys
from tauframe.cli import main
try:
    main(sys.argv[1:])
except SystemExit:
    pass
print(",".join(m for m in {heavy!r} if m in sys.modules))
"""


@pytest.mark.parametrize("argv", [["--help"], ["--version"], ["run", "--help"]])
def test_cli_help_and_version_import_no_numpy_opencv_or_pydantic(argv: list[str]) -> None:
    """Commands are imported lazily: asking for help must not cost numpy, OpenCV and
    pydantic (0.5-0.8 s), so it is checked in a fresh interpreter."""
    done = subprocess.run(
        [sys.executable, "-c", LIGHT_PROBE.format(heavy=HEAVY), *argv],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 0, done.stderr
    *_, loaded = done.stdout.splitlines() or [""]
    assert loaded == "", f"tauframe {' '.join(argv)} imported {loaded}"


def test_cli_version_is_the_installed_distributions() -> None:
    """One version: pyproject.toml reads it from tauframe.__version__."""
    from importlib import metadata

    assert metadata.version("tauframe") == __version__
    done = cli("--version")
    assert done.returncode == 0 and done.stdout == f"tauframe {__version__}\n"


def test_cli_every_command_registers_a_handler() -> None:
    """One way to register a command: each module's add_parser sets its handler."""
    from tauframe.cli import COMMANDS, build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    assert len(sub.choices) == len(COMMANDS)
    for name, command in sub.choices.items():
        assert callable(command.get_default("handler")), name


def test_cli_logic_modules_take_typed_arguments_not_a_namespace() -> None:
    """Parsing lives in tauframe/cli only: the logic takes paths, numbers and option
    dataclasses, so it can be called (and tested) without a command line."""
    package = ROOT / "tauframe"
    parsing = [
        str(path.relative_to(ROOT))
        for path in sorted(package.rglob("*.py"))
        if package / "cli" not in path.parents and "argparse" in path.read_text()
    ]
    assert parsing == []


def test_cli_closed_pipe_is_not_a_bug() -> None:
    """`tauframe schema | head` closes the pipe early: exit 0, no traceback. The schema
    (about 90 kB) is larger than a pipe's buffer, so the write really hits the closed end."""
    tauframe = str(Path(sys.executable).with_name("tauframe"))
    proc = subprocess.Popen([tauframe, "schema"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert proc.stdout is not None and proc.stderr is not None
    assert proc.stdout.read(10)
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=60) == 0, err
    assert "Traceback" not in err and "internal error" not in err
