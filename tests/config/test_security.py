"""A config is data: no value imports or runs code, and output is never overwritten
silently. Each payload would create a marker file if it ever ran."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from tauframe.cli import main

TAUFRAME = str(Path(sys.executable).with_name("tauframe"))
HEAD = "platform: {type: synthetic, frames: 3, width: 64, height: 48}\n"


def payloads(marker: Path) -> dict[str, str]:
    touch = f"['touch {marker}']"
    return {
        "object/apply": f"seed: !!python/object/apply:os.system {touch}\n",
        "object/new": f"seed: !!python/object/new:os.system {touch}\n",
        "name": "seed: !!python/name:os.system\n",
        "module": "seed: !!python/module:os\n",
        "object": "run: !!python/object:argparse.Namespace {max_frames: 1}\n",
        "in a list": f"supervisor:\n  rules:\n    - !!python/object/apply:os.system {touch}\n",
        "behind an alias": f"x: &p !!python/object/apply:os.system {touch}\nseed: *p\n",
        "local tag": "seed: !shell touch marker\n",
    }


@pytest.mark.parametrize(
    "name",
    [
        "object/apply",
        "object/new",
        "name",
        "module",
        "object",
        "in a list",
        "behind an alias",
        "local tag",
    ],
)
def test_security_yaml_tags_are_refused_without_side_effect(
    name: str, tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    marker = tmp_path / "marker"
    cfg = tmp_path / "evil.yaml"
    cfg.write_text(HEAD + payloads(marker)[name])
    for verb in (["validate", str(cfg)], ["run", str(cfg), "--out", str(tmp_path / "o")]):
        assert main(verb) == 2
        (line,) = capsys.readouterr().err.splitlines()
        assert line.startswith(f"tauframe: error: {cfg}:") and "is not allowed" in line, line
    assert not marker.exists() and not (tmp_path / "o").exists()


def test_security_set_values_are_safe_loaded_too(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    marker = tmp_path / "marker"
    cfg = tmp_path / "ok.yaml"
    cfg.write_text(HEAD)
    value = f"seed=!!python/object/apply:os.system ['touch {marker}']"
    assert main(["validate", str(cfg), "--set", value]) == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert f"{cfg}: --set seed: value " in line and "is not allowed" in line
    assert not marker.exists()


def test_security_a_tag_is_refused_in_a_real_process(tmp_path: Path) -> None:
    marker = tmp_path / "marker"
    cfg = tmp_path / "evil.yaml"
    cfg.write_text(HEAD + payloads(marker)["object/apply"])
    done = subprocess.run(
        [TAUFRAME, "run", str(cfg), "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        timeout=60,
        cwd=tmp_path,
    )
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert done.stderr == (
        f"tauframe: error: {cfg}:2: seed: YAML error: tag"
        " '!!python/object/apply:os.system' is not allowed: a config holds plain data"
        " (mappings, lists, strings, numbers, booleans, null)\n"
    )
    assert not marker.exists() and not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    "stage",
    [
        "os.system",
        "os:system",
        "tauframe.plugins.detectors.orb:OrbDetector",
        "tauframe.plugins.detectors.orb.OrbDetector",
        "__import__('os').system('touch marker')",
    ],
)
def test_security_a_module_path_is_just_an_unknown_stage(
    stage: str, tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    cfg = tmp_path / "stage.yaml"
    (tmp_path / "ok.yaml").write_text(HEAD)
    assert main(["validate", str(tmp_path / "ok.yaml"), "--quiet"]) == 0  # imports done
    cfg.write_text(HEAD + f'detector: {{type: "{stage}"}}\n')
    modules = set(sys.modules)
    assert main(["validate", str(cfg)]) == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith(f"tauframe: error: {cfg}:2: detector.type: unknown type ")
    assert "(registered: " in line
    assert not (tmp_path / "marker").exists()
    assert set(sys.modules) - modules == set()  # nothing was imported to find out


def test_security_non_empty_out_is_refused_unless_forced(tmp_path: Path) -> None:
    cfg = tmp_path / "c.yaml"
    cfg.write_text(HEAD)
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    (out / "frames.csv").write_text("precious\n")

    def run(*extra: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            [TAUFRAME, "run", str(cfg), "--out", str(out), "--quiet", "--no-plots", *extra],
            capture_output=True,
            text=True,
            timeout=120,
        )

    refused = run()
    assert refused.returncode == 2
    assert refused.stderr == (
        f"tauframe: error: --out {out}: directory is not empty (use --force to write into it)\n"
    )
    assert (out / "frames.csv").read_text() == "precious\n"  # untouched
    assert sorted(p.name for p in out.iterdir()) == ["frames.csv", "notes.txt"]
    forced = run("--force")
    assert forced.returncode == 0, forced.stderr
    assert (out / "notes.txt").read_text() == "mine"  # only the run's own files are replaced
    assert (out / "frames.csv").read_text().startswith("frame,")
    file_out = subprocess.run(
        [TAUFRAME, "run", str(cfg), "--out", str(out / "notes.txt"), "--quiet"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert file_out.returncode == 2 and "exists and is not a directory" in file_out.stderr


def test_security_stage_code_comes_only_from_entry_points(tmp_path: Path) -> None:
    """A module on the path with tauframe hooks is not loaded because it is there (or
    because a config names it): only an installed entry point registers stages."""
    (tmp_path / "sneaky_stage.py").write_text(
        "import pathlib\npathlib.Path(__file__).with_name('imported').write_text('yes')\n"
    )
    cfg = tmp_path / "c.yaml"
    cfg.write_text(HEAD + "detector: {type: sneaky_stage}\n")
    done = subprocess.run(
        [TAUFRAME, "validate", str(cfg)],
        capture_output=True,
        text=True,
        timeout=60,
        cwd=tmp_path,
        env={**os.environ, "PYTHONPATH": str(tmp_path)},
    )
    assert done.returncode == 2 and "unknown type 'sneaky_stage'" in done.stderr
    assert not (tmp_path / "imported").exists()
