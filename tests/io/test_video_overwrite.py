"""``--video`` keeps an existing file unless ``--force`` (issue 14, item 5), as
``--out`` and ``--record`` keep theirs."""

from __future__ import annotations

from pathlib import Path

import pytest

from tauframe.cli import main

ROOT = Path(__file__).resolve().parents[2]
SMALL = ["platform.frames=4", "platform.width=160", "platform.height=120"]


def run(tmp_path: Path, out: str, *extra: str) -> int:
    sets = [a for s in SMALL for a in ("--set", s)]
    config = str(ROOT / "configs" / "demo.yaml")
    args = ["run", config, "--out", str(tmp_path / out), "--quiet", "--no-plots", *sets]
    return main([*args, "--video", str(tmp_path / "v.mp4"), *extra])


def test_video_refuses_an_existing_file_without_force(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    video = tmp_path / "v.mp4"
    video.write_bytes(b"the first run's video")
    assert run(tmp_path, "a") == 2
    err = capsys.readouterr().err
    assert (
        err == f"tauframe: error: --video {video}: exists already (use --force to overwrite it)\n"
    )
    assert video.read_bytes() == b"the first run's video"
    assert not (tmp_path / "a").exists()  # refused before anything was written
    assert run(tmp_path, "b", "--force") == 0
    assert video.stat().st_size > 1000 and video.read_bytes()[:4] != b"the "


def test_video_that_is_a_directory_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "v.mp4").mkdir()
    assert run(tmp_path, "a", "--force") == 2
    assert "is a directory" in capsys.readouterr().err
