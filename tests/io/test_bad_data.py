"""Bad configs and bad recordings: exit status 2 and one line naming the place, or a
documented, counted skip (replay ``on_bad_frame: skip``); never a traceback."""

from __future__ import annotations

import json
import logging
import math
import re
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest
from tauframe.plugins.platforms.replay import ReplayConfig, ReplayPlatform

from tauframe.cli import main
from tauframe.core.synthetic import PlaneScene
from tauframe.core.types import Frame
from tauframe.errors import ConfigError, DataError

TAUFRAME = str(Path(sys.executable).with_name("tauframe"))
HEAD = "version: 1\nplatform: {type: synthetic, frames: 5}\n"  # lines 1-2
EXPLICIT = HEAD + "rois:\n  type: explicit\n  regions:\n"  # a region list from line 6
SCENE = PlaneScene(width=160, height=120, hfov_rad=math.radians(70.0), fps=30.0, v=1.0, seed=2)


def alias_bomb() -> str:
    lines = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for i in range(1, 10):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]")
    return HEAD + "\n".join(lines) + "\n"


#: case -> (config text, line or None, dotted field, a fragment of the message)
BAD_CONFIGS: dict[str, tuple[str | bytes, int | None, str, str]] = {
    # the parser notices at the end of the stream, in the list's second item
    "yaml syntax": (HEAD + "flow: {type: pyrlk, win_size: [3\n", 4, "flow.win_size.1", "YAML"),
    "tab indent": (HEAD + "detector:\n\ttype: orb\n", 4, "detector", "tabs"),
    "wrong type": (HEAD + "flow: {type: pyrlk, win_size: big}\n", 3, "flow.win_size", "integer"),
    "negative rate": (
        "platform: {type: synthetic, fps: -30}\n",
        1,
        "platform.fps",
        "greater than 0 (got -30)",
    ),
    "infinite rate": ("platform: {type: synthetic, fps: .inf}\n", 1, "platform.fps", "finite"),
    "nan threshold": (HEAD + "rois: {type: paper5, trim: .nan}\n", 3, "rois.trim", "nan"),
    "trim 0.5": (HEAD + "rois: {type: paper5, trim: 0.5}\n", 3, "rois.trim", "less than 0.5"),
    "zero-size roi": (
        EXPLICIT + "    - {name: a, x0: 0.2, y0: 0, x1: 0.2, y1: 1}\n",
        6,
        "rois.regions.0",
        "x0 (0.2) must be less than x1 (0.2)",
    ),
    "x1 < x0": (
        EXPLICIT + "    - {name: a, x0: 0.6, y0: 0, x1: 0.2, y1: 1}\n",
        6,
        "rois.regions.0",
        "x0 (0.6) must be less than x1 (0.2)",
    ),
    "empty roi list": (HEAD + "rois: {type: explicit, regions: []}\n", 3, "rois", "at least one"),
    "duplicate roi names": (
        EXPLICIT
        + "    - {name: a, x0: 0, y0: 0, x1: 0.5, y1: 1}\n"
        + "    - {name: a, x0: 0.5, y0: 0, x1: 1, y1: 1}\n",
        3,
        "rois",
        "duplicate ROI names a",
    ),
    "unknown key": (HEAD + "flow: {type: pyrlk, win_sz: 9}\n", 3, "flow.win_sz", "win_size"),
    "unknown section": (HEAD + "detectr: {type: orb}\n", 3, "detectr", "'detector'"),
    "unknown stage": (HEAD + "detector: {type: orbb}\n", 3, "detector.type", "'orb'"),
    "module path as stage": (
        HEAD + "detector: {type: 'os:system'}\n",
        3,
        "detector.type",
        "unknown type 'os:system'",
    ),
    "controller names a missing roi": (
        HEAD + "controllers:\n  main: {type: tau_balancing, pairs: [{left: zz, right: r, k: 1}]}\n",
        None,
        "controllers.main",
        "ROI 'zz' is not in the layout",
    ),
    "roi estimator names a missing roi": (
        HEAD + "rois: {type: paper5, estimator: divergence, estimator_rois: [c, zz]}\n",
        None,
        "rois.estimator_rois",
        "ROI 'zz' is not in the layout",
    ),
    "unknown roi estimator": (
        HEAD + "rois: {type: paper5, estimator: curl}\n",
        3,
        "rois.estimator",
        "'divergence'",
    ),
    "unknown foe source": (
        HEAD + "tau: {type: magnitude, centre: foe, foe: {source: gps}}\n",
        3,
        "tau.foe.source",
        "'velocity'",
    ),
    "rule names a missing controller": (
        HEAD + "supervisor: {rules: [{when: any, use: nobody}]}\n",
        None,
        "supervisor.rules.0.use",
        "no controller named 'nobody'",
    ),
    "python object tag": (
        HEAD + "seed: !!python/object/apply:os.getpid []\n",
        3,
        "seed",
        "tag '!!python/object/apply:os.getpid' is not allowed",
    ),
    "custom tag": (HEAD + "run: !include other.yaml\n", 3, "run", "tag '!include'"),
    "control character in a key": (
        HEAD + 'controllers:\n  "a\\nb": {type: tau_balancing}\n',
        4,
        "controllers",
        "key 'a\\nb' has control characters",
    ),
    "duplicate key": (HEAD + "seed: 1\nseed: 2\n", 4, "seed", "duplicate key (first on line 3)"),
    "huge document": (
        HEAD + "# " + "x" * 1_100_000 + "\n",
        None,
        "(top level)",
        "at most 1000000",
    ),
    "alias bomb": (alias_bomb(), 8, "a5.1", "aliases counted as copies"),
    "deep nesting": (
        HEAD + "run: " + "[" * 200 + "]" * 200 + "\n",
        3,
        "run.0.0.0.(57 more).0.0.0",
        "nested deeper than 64",
    ),
    "not a mapping": ("- platform\n- detector\n", None, "(top level)", "expected a mapping"),
    "two documents": (HEAD + "---\nseed: 1\n", 3, "(top level)", "one YAML document"),
    "not utf-8": (b"platform: {type: synthetic}\nseed: \xff\xfe\n", None, "(top level)", "UTF-8"),
    "faults out of range": (
        HEAD + "faults: {drop: {p: 1.5}}\n",
        3,
        "faults.drop.p",
        "less than or equal to 1",
    ),
    "faults unknown": (HEAD + "faults: {dorp: {p: 0.5}}\n", 3, "faults.dorp", "'drop'"),
    "replay option": (
        "platform: {type: replay, path: x, on_bad_frame: maybe}\n",
        1,
        "platform.on_bad_frame",
        "'error' or 'skip'",
    ),
}


def write_config(tmp_path: Path, text: str | bytes) -> Path:
    path = tmp_path / "bad.yaml"
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text)
    return path


def shape(path: Path, line: int | None, field: str) -> re.Pattern[str]:
    where = f":{line}" if line is not None else ""
    return re.compile(rf"tauframe: error: {re.escape(str(path))}{where}: {re.escape(field)}: \S.*")


@pytest.mark.parametrize("case", sorted(BAD_CONFIGS))
def test_bad_config_is_one_line_with_file_line_and_field(
    case: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text, line, field, fragment = BAD_CONFIGS[case]
    path = write_config(tmp_path, text)
    started = time.perf_counter()
    assert main(["validate", str(path), "--quiet"]) == 2
    assert time.perf_counter() - started < 5.0  # the alias bomb is refused, not expanded
    out, err = capsys.readouterr()
    assert out == ""
    (got,) = err.splitlines()
    assert shape(path, line, field).fullmatch(got), got
    assert fragment in got
    assert "Traceback" not in err


def test_bad_config_through_a_real_process_is_one_line(tmp_path: Path) -> None:
    for case in ("tab indent", "alias bomb", "python object tag"):
        text, line, field, fragment = BAD_CONFIGS[case]
        path = write_config(tmp_path, text)
        done = subprocess.run(
            [TAUFRAME, "validate", str(path)], capture_output=True, text=True, timeout=60
        )
        assert done.returncode == 2, case
        assert done.stdout == "" and "Traceback" not in done.stderr
        (got,) = done.stderr.splitlines()
        assert shape(path, line, field).fullmatch(got) and fragment in got, got


def test_bad_config_many_problems_are_capped(tmp_path: Path) -> None:
    regions = "".join(f"    - {{name: r{i}, x0: 0.5, y0: 0, x1: 0.1, y1: 1}}\n" for i in range(60))
    path = write_config(tmp_path, EXPLICIT + regions)
    from tauframe.config.model import load
    from tauframe.extend.manager import load_registry

    with pytest.raises(ConfigError, match="and 40 more problems") as exc:
        load(path, load_registry())
    assert len(exc.value.problems) == 21


# --- recordings -----------------------------------------------------------------


def write_pngs(folder: Path, frames: list[Frame]) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    for f in frames:
        assert cv2.imwrite(str(folder / f"{f.index:06d}.png"), f.image)
    return folder


def replay(**kw: Any) -> list[Frame]:
    with ReplayPlatform(ReplayConfig(**kw)) as platform:
        return list(platform.frames())


def write_video(path: Path, frames: list[Frame], fourcc: str) -> Path:
    h, w = frames[0].image.shape
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*fourcc), 30.0, (w, h))
    if not writer.isOpened():
        pytest.skip(f"OpenCV cannot write {fourcc} here")
    for f in frames:
        writer.write(cv2.cvtColor(f.image, cv2.COLOR_GRAY2BGR))
    writer.release()
    return path


@pytest.fixture(scope="module")
def frames() -> list[Frame]:
    return list(SCENE.frames(30))


def test_bad_data_partly_unreadable_folder_errors_or_skips_each(
    tmp_path: Path, frames: list[Frame], caplog: pytest.LogCaptureFixture
) -> None:
    folder = write_pngs(tmp_path / "img", frames[:8])
    (folder / "000002.png").write_bytes(b"")  # empty
    (folder / "000005.png").write_bytes((folder / "000005.png").read_bytes()[:60])  # truncated
    with pytest.raises(DataError, match=r"000002.png: frame 2: cannot read this image$"):
        replay(path=str(folder))
    platform = ReplayPlatform(ReplayConfig(path=str(folder), on_bad_frame="skip"))
    with caplog.at_level(logging.WARNING):
        got = list(platform.frames())
    assert [f.index for f in got] == [0, 1, 3, 4, 6, 7]
    assert platform.metrics()["frames_skipped"] == 2
    warnings = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warnings) == 2
    assert warnings[0].endswith("000002.png: frame 2: cannot read this image; skipped"
                                " (on_bad_frame: skip)")  # fmt: skip


def test_bad_data_size_change_and_time_order_are_skipped_when_asked(
    tmp_path: Path, frames: list[Frame]
) -> None:
    folder = write_pngs(tmp_path / "img", frames[:6])
    cv2.imwrite(str(folder / "000003.png"), np.zeros((60, 80), np.uint8))
    times = tmp_path / "t.txt"
    times.write_text("0.0\n0.1\n0.1\n0.3\n0.05\n0.5\n")  # frame 2 repeats, frame 4 goes back
    with pytest.raises(DataError, match=r"t.txt: timestamps must increase; line 3 \(0.1\)"):
        replay(path=str(folder), timestamps=str(times))
    platform = ReplayPlatform(
        ReplayConfig(path=str(folder), timestamps=str(times), on_bad_frame="skip")
    )
    got = list(platform.frames())
    assert [(f.index, f.t) for f in got] == [(0, 0.0), (1, 0.1), (5, 0.5)]
    assert platform.metrics()["frames_skipped"] == 3  # 2: time, 3: size, 4: time
    assert all(f.image.shape == (120, 160) for f in got)


def test_bad_data_every_frame_bad_is_an_error_even_when_skipping(tmp_path: Path) -> None:
    folder = tmp_path / "img"
    folder.mkdir()
    for i in range(3):
        (folder / f"{i}.png").write_bytes(b"junk")
    with pytest.raises(DataError, match=r"img: no readable frame"):
        replay(path=str(folder), on_bad_frame="skip")


def test_bad_data_truncated_video_is_an_error_or_a_counted_skip(
    tmp_path: Path, frames: list[Frame]
) -> None:
    video = write_video(tmp_path / "clip.avi", frames, "MJPG")
    data = video.read_bytes()
    cut = tmp_path / "cut.avi"
    cut.write_bytes(data[: int(len(data) * 0.6)])
    with pytest.raises(DataError, match=r"cut.avi: frame 1\d: the video ends here but claims 30"):
        replay(path=str(cut))
    platform = ReplayPlatform(ReplayConfig(path=str(cut), on_bad_frame="skip"))
    got = list(platform.frames())
    assert 10 <= len(got) < 30
    assert len(got) + platform.metrics()["frames_skipped"] == 30
    assert [f.index for f in got] == list(range(len(got)))


def test_bad_data_corrupt_video_frames_in_the_middle(tmp_path: Path, frames: list[Frame]) -> None:
    video = write_video(tmp_path / "clip.mp4", frames, "mp4v")
    damaged = bytearray(video.read_bytes())
    middle = len(damaged) // 2
    damaged[middle : middle + 2000] = bytes(2000)
    bad = tmp_path / "bad.mp4"
    bad.write_bytes(bytes(damaged))
    platform = ReplayPlatform(ReplayConfig(path=str(bad), on_bad_frame="skip"))
    got = list(platform.frames())
    skipped = platform.metrics()["frames_skipped"]
    if skipped == 0:
        pytest.skip("this OpenCV/FFmpeg decodes the damaged frames (as garbage)")
    indices = [f.index for f in got]
    assert len(indices) + skipped <= 30
    assert max(indices) > min(set(range(30)) - set(indices))  # good frames after the hole
    assert [f.t for f in got] == pytest.approx([i / 30 for i in indices])  # times keep the gap
    with pytest.raises(DataError, match=r"bad.mp4: frame \d+: cannot decode this frame"):
        replay(path=str(bad))


def write_kitti(folder: Path, frames: list[Frame]) -> Path:
    write_pngs(folder / "image_0", frames)
    poses = [f.truth.T_world_cam[:3].reshape(-1) for f in frames if f.truth is not None]
    np.savetxt(folder / "poses.txt", np.array(poses), fmt="%.12e")
    return folder


def test_bad_data_mismatched_poses_are_errors(tmp_path: Path, frames: list[Frame]) -> None:
    folder = write_kitti(tmp_path / "seq", frames[:4])
    poses = (folder / "poses.txt").read_text().splitlines()
    (folder / "poses.txt").write_text("\n".join(poses[:3]) + "\n")
    with pytest.raises(DataError, match=r"poses.txt: 3 entries for 4 images; counts must match"):
        replay(path=str(folder))
    broken = [*poses[:2], " ".join(["nan"] * 12), *poses[3:]]
    (folder / "poses.txt").write_text("\n".join(broken) + "\n")
    with pytest.raises(DataError, match=r"poses.txt: pose 3: expected finite numbers"):
        replay(path=str(folder))
    sheared = [*poses[:1], "2 0 0 0 0 1 0 0 0 0 1 0", *poses[2:]]
    (folder / "poses.txt").write_text("\n".join(sheared) + "\n")
    with pytest.raises(DataError, match=r"poses.txt: pose 2: its left 3x3 is not a rotation"):
        replay(path=str(folder), on_bad_frame="skip")  # the recording, not a frame: no skip


def run_cli(cfg: Path, out: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [TAUFRAME, "run", str(cfg), "--out", str(out), "--quiet", "--no-plots"],
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_bad_data_skip_is_logged_and_counted_in_summary(
    tmp_path: Path, frames: list[Frame]
) -> None:
    folder = write_pngs(tmp_path / "img", frames[:12])
    (folder / "000004.png").write_bytes(b"nope")
    (folder / "000009.png").write_bytes(b"nope")
    cfg = tmp_path / "r.yaml"
    cfg.write_text(f"platform: {{type: replay, path: {folder}, fps: 30, on_bad_frame: skip}}\n")
    done = run_cli(cfg, tmp_path / "out")
    assert done.returncode == 0, done.stderr
    assert done.stderr.splitlines() == [
        f"tauframe: WARNING: {folder / '000004.png'}: frame 4: cannot read this image;"
        " skipped (on_bad_frame: skip)",
        f"tauframe: WARNING: {folder / '000009.png'}: frame 9: cannot read this image;"
        " skipped (on_bad_frame: skip)",
    ]
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["frames_skipped"] == 2 and summary["frames"] == 10


def test_bad_data_errors_reach_the_cli_as_one_line(tmp_path: Path, frames: list[Frame]) -> None:
    folder = write_pngs(tmp_path / "img", frames[:5])
    (folder / "000003.png").write_bytes(b"nope")
    empty = tmp_path / "empty"
    empty.mkdir()
    cases = {
        "missing": (f"{{type: replay, path: {tmp_path / 'absent'}}}", "no such file or directory"),
        "empty": (f"{{type: replay, path: {empty}}}", "no images"),
        "unreadable": (f"{{type: replay, path: {folder}}}", "frame 3: cannot read this image"),
    }
    for name, (platform, fragment) in cases.items():
        cfg = tmp_path / f"{name}.yaml"
        cfg.write_text(f"platform: {platform}\n")
        done = run_cli(cfg, tmp_path / f"out-{name}")
        assert done.returncode == 2, (name, done.stderr)
        (line,) = done.stderr.splitlines()
        assert line.startswith("tauframe: error: ") and fragment in line, line


def test_bad_data_truncated_bag_through_the_cli(tmp_path: Path, frames: list[Frame]) -> None:
    pytest.importorskip("rosbags")
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_JAZZY)
    T = ts.types
    bag = tmp_path / "bag"
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        conn = w.add_connection("/cam", "sensor_msgs/msg/Image", typestore=ts)
        for k, f in enumerate(frames[:10]):
            sec, ns = divmod(round(f.t * 1e9) + 10**11, 10**9)
            header = T["std_msgs/msg/Header"](
                stamp=T["builtin_interfaces/msg/Time"](sec=sec, nanosec=ns), frame_id="cam"
            )
            msg = T["sensor_msgs/msg/Image"](
                header=header, height=120, width=160, encoding="mono8", is_bigendian=0,
                step=160, data=f.image.reshape(-1),
            )  # fmt: skip
            w.write(conn, 10**11 + k * 33_000_000, ts.serialize_cdr(msg, "sensor_msgs/msg/Image"))
    (file,) = bag.glob("*.mcap")
    whole = file.read_bytes()
    cfg = tmp_path / "b.yaml"
    cfg.write_text(f"platform: {{type: rosbag, path: {bag}}}\n")
    for fraction in (0.5, 0.9):
        file.write_bytes(whole[: int(len(whole) * fraction)])
        done = run_cli(cfg, tmp_path / f"out{fraction}")
        assert "Traceback" not in done.stderr, done.stderr
        assert done.returncode == 2, done.stderr
        (line,) = done.stderr.splitlines()
        assert "cannot read the bag, truncated or corrupt?" in line
