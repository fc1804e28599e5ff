"""A killed ``--record FILE.mcap`` (issue 14): its ``FILE.mcap.partial/`` no longer
blocks the path; the messages it holds are recovered to ``FILE.recovered.mcap``,
which rosbags reads, and a partial still being written is left alone."""

from __future__ import annotations

import logging
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("rosbags")

from rosbags.highlevel import AnyReader, AnyReaderError

from tauframe.cli import main
from tauframe.errors import UserError
from tauframe.io.record import Recorder
from tauframe.io.salvage import MAGIC, complete_records, recover_partial, salvage_mcap

ROOT = Path(__file__).resolve().parents[2]
DEMO = str(ROOT / "configs" / "demo.yaml")
TAUFRAME = str(Path(sys.executable).with_name("tauframe"))


def images(path: Path) -> int:
    with AnyReader([path]) as reader:
        conns = [c for c in reader.connections if c.topic == "/tauframe/image"]
        return sum(1 for _ in reader.messages(connections=conns))


def killed_recording(tmp_path: Path) -> tuple[Path, Path]:
    """A real ``tauframe run --record`` SIGKILLed once its partial MCAP has data."""
    target = tmp_path / "x.mcap"
    inner = tmp_path / "x.mcap.partial" / "x.mcap.partial.mcap"
    run = [TAUFRAME, "run", DEMO, "--out", str(tmp_path / "run1"), "--quiet", "--no-plots"]
    slow = ["--set", "platform.frames=3000", "--set", "platform.speed=0.001"]
    proc = subprocess.Popen([*run, *slow, "--record", str(target)], stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 90
        while not (inner.is_file() and inner.stat().st_size > 3_000_000):
            assert proc.poll() is None, "the recording ended before it could be killed"
            assert time.monotonic() < deadline, "no data in the partial recording"
            time.sleep(0.05)
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(30)
    assert not target.exists() and inner.is_file()
    return target, inner.parent


@pytest.mark.slow
def test_a_killed_recording_is_recovered_and_frees_its_path(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    target, partial = killed_recording(tmp_path)
    with pytest.raises(AnyReaderError, match="magic is invalid"):  # unreadable as it was
        images(partial / "x.mcap.partial.mcap")
    run = ["run", DEMO, "--out", str(tmp_path / "run2"), "--max-frames", "2", "--quiet"]
    with caplog.at_level(logging.WARNING):
        assert main([*run, "--no-plots", "--record", str(target)]) == 0
    recovered = tmp_path / "x.recovered.mcap"
    (warning,) = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert f"{partial} was left by a killed recording: recovered to {recovered}" in warning
    assert not partial.exists()
    assert images(recovered) > 3  # the frames recorded before the kill
    assert images(target) == 2  # and the new recording, where it was asked for


def test_salvage_keeps_whole_records_only(tmp_path: Path) -> None:
    path = tmp_path / "a.mcap"
    rec = Recorder(path)
    rec.close()  # an empty but finished recording: header, summary, footer
    data = path.read_bytes()
    end = complete_records(data)
    assert end > len(MAGIC) and data[end] == 0x0F  # stops at DataEnd
    for cut in (end - 1, end - 5, len(MAGIC) + 3):  # a record cut short is left out
        assert complete_records(data[:cut]) < cut
    assert complete_records(b"not an mcap file") == 0
    src = tmp_path / "cut.mcap"
    src.write_bytes(data[: end - 1])
    assert salvage_mcap(src, tmp_path / "out.mcap")
    assert images(tmp_path / "out.mcap") == 0  # readable (no messages in this one)


def test_a_partial_being_written_is_refused_not_touched(tmp_path: Path) -> None:
    target = tmp_path / "x.mcap"
    live = Recorder(target)  # holds the lock on x.mcap.partial/
    try:
        with pytest.raises(UserError, match="being written by another run"):
            Recorder(target)
        assert (tmp_path / "x.mcap.partial").is_dir()
    finally:
        live.close()
    assert target.is_file() and not (tmp_path / "x.mcap.partial").exists()


def test_a_partial_that_is_not_a_recording_is_refused(tmp_path: Path) -> None:
    partial = tmp_path / "x.mcap.partial"
    partial.mkdir()
    (partial / "notes.txt").write_text("mine\n")
    with pytest.raises(UserError, match="is not an unfinished tauframe recording"):
        Recorder(tmp_path / "x.mcap")
    assert (partial / "notes.txt").is_file()


def test_an_empty_partial_is_removed_with_a_warning(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    partial = tmp_path / "x.mcap.partial"
    partial.mkdir()
    (partial / "x.mcap.partial.mcap").write_bytes(MAGIC[:5])  # killed at once
    with caplog.at_level(logging.WARNING):
        assert recover_partial(tmp_path / "x.mcap", partial) is None
    assert not partial.exists()
    assert "empty: removed" in caplog.text
