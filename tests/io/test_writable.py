"""Places that cannot be written (issue 14, item 6): ``run --out``, ``--record``,
``report --out`` and ``sweep --out`` under /proc, under a file, on an immutable folder
and on a read-only file system are one line naming the option and the path, exit 2.

We run as root, for whom permission bits are no obstacle, so each case uses a
mechanism that stops root too: /proc, a file in the way, ``chattr +i`` and a
read-only tmpfs mount; the last two are skipped, with the reason, where this
machine cannot make them.
"""

from __future__ import annotations

import shutil
import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest

from tauframe.cli import main

ROOT = Path(__file__).resolve().parents[2]
DEMO = str(ROOT / "configs" / "demo.yaml")
FAST = ["--max-frames", "2", "--quiet", "--no-plots", "--set", "platform.frames=5"]


def _make(folder: Path, make: list[str], undo: list[str], why: str) -> Iterator[Path]:
    """``folder`` after ``make`` (skipped with ``why`` and the tool's words if it
    fails), ``undo`` afterwards."""
    if shutil.which(make[0]) is None:
        pytest.skip(f"no {make[0]} command")
    made = subprocess.run([*make, str(folder)], capture_output=True, text=True)
    if made.returncode != 0:
        pytest.skip(f"{why}: {made.stderr.strip()}")
    try:
        yield folder
    finally:
        subprocess.run([*undo, str(folder)], check=False)


@pytest.fixture
def read_only(tmp_path: Path) -> Iterator[Path]:
    """A folder on a read-only tmpfs (skipped where mounting is not permitted)."""
    (tmp_path / "ro").mkdir()
    mount = ["mount", "-t", "tmpfs", "-o", "ro,size=1m", "tmpfs"]
    yield from _make(tmp_path / "ro", mount, ["umount"], "cannot mount a read-only tmpfs here")


@pytest.fixture
def immutable(tmp_path: Path) -> Iterator[Path]:
    """A folder with the immutable attribute (skipped where chattr cannot set it)."""
    (tmp_path / "imm").mkdir()
    yield from _make(tmp_path / "imm", ["chattr", "+i"], ["chattr", "-i"], "no chattr +i here")


def one_line(argv: list[str], capsys: pytest.CaptureFixture[str], *fragments: str) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err, err
    (line,) = err.strip().splitlines()
    assert line.startswith("tauframe: error: "), line
    for fragment in fragments:
        assert fragment in line, line
    return line


@pytest.fixture
def a_file(tmp_path: Path) -> Path:
    path = tmp_path / "plain"
    path.write_text("in the way\n")
    return path


def test_run_out_under_proc_and_under_a_file(
    a_file: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    one_line(["run", DEMO, "--out", "/proc/tauframe-run", *FAST], capsys, "--out /proc/")
    line = one_line(["run", DEMO, "--out", str(a_file / "run"), *FAST], capsys, "--out")
    assert f"{a_file} is a file" in line


def test_run_out_on_an_immutable_folder(
    immutable: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    one_line(["run", DEMO, "--out", str(immutable / "run"), *FAST], capsys, str(immutable))
    # an existing, empty, immutable run directory: created already, written never
    one_line(["run", DEMO, "--out", str(immutable), "--force", *FAST], capsys, "--out")


def test_run_out_and_record_on_a_read_only_file_system(
    read_only: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    one_line(["run", DEMO, "--out", str(read_only / "run"), *FAST], capsys, "Read-only")
    for record in (read_only / "x.mcap", read_only / "bag"):
        out = tmp_path / f"run-{record.name}"
        line = one_line(["run", DEMO, "--out", str(out), "--record", str(record), *FAST], capsys)
        assert f"--record {record}" in line and "Read-only" in line, line
        assert not out.exists()  # refused before the run directory is written


def test_record_under_proc_and_under_a_file(
    a_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = str(tmp_path / "run")
    one_line(["run", DEMO, "--out", out, "--record", "/proc/x.mcap", *FAST], capsys, "--record")
    line = one_line(["run", DEMO, "--out", out, "--record", str(a_file / "x.mcap"), *FAST], capsys)
    assert "is not a folder" in line, line


def test_report_out_that_cannot_be_written(
    read_only: Path, a_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = tmp_path / "run"
    assert main(["run", DEMO, "--out", str(run), *FAST]) == 0
    capsys.readouterr()
    for out, why in (
        (read_only / "report.html", "Read-only"),
        (Path("/proc/report.html"), "/proc"),
        (a_file / "report.html", "is a file"),
        (run, "Is a directory"),
    ):
        one_line(["report", str(run), "--out", str(out)], capsys, f"--out {out}", why)


def test_sweep_out_that_cannot_be_written(
    a_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    sweep = tmp_path / "s.yaml"
    sweep.write_text(f"base: {DEMO}\nset: {{platform.frames: 5}}\n")
    for out in ("/proc/tauframe-sweep", str(a_file / "sweep")):
        one_line(["sweep", str(sweep), "--out", out, "--quiet"], capsys, f"--out {out}")
