"""--record: a run written as standard ROS 2 messages, read back with rosbags."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("rosbags")

from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from tauframe.config.model import validate
from tauframe.core.pipeline import FrameResult, Pipeline
from tauframe.errors import UserError
from tauframe.extend.registry import Registry
from tauframe.io.record import TYPES, Recorder


def record(registry: Registry, path: Path, frames: int = 12) -> list[FrameResult]:
    config = validate(
        {
            "platform": {
                "type": "synthetic", "frames": frames, "width": 320, "height": 240,
                "distance_m": 8.0, "yaw_rate": 0.2,
            },
            "rois": {"type": "paper5", "min_count": 3},
            "supervisor": {"redetect": {"max_features": 300, "min_tracks": 50}},
        },
        registry,
        "test",
    )  # fmt: skip
    results: list[FrameResult] = []
    recorder = Recorder(path)

    def listener(r: FrameResult) -> None:
        results.append(r)
        recorder(r)

    try:
        Pipeline(config, registry).run(listener)
    finally:
        assert recorder.close() == path
    return results


def read(path: Path) -> dict[str, list[tuple[int, Any]]]:
    out: dict[str, list[tuple[int, Any]]] = {}
    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        assert types == {f"/tauframe/{k}": v for k, v in TYPES.items()}
        for conn, t, raw in reader.messages(connections=reader.connections):
            out.setdefault(conn.topic, []).append((t, reader.deserialize(raw, conn.msgtype)))
    return out


@pytest.mark.parametrize("name", ["run.mcap", "run_bag"])
def test_record_reads_back_with_rosbags(name: str, registry: Registry, tmp_path: Path) -> None:
    path = tmp_path / name
    results = record(registry, path)
    if name.endswith(".mcap"):
        assert path.is_file() and path.read_bytes()[:8] == b"\x89MCAP0\r\n"
        assert not (tmp_path / f"{name}.partial").exists()
    else:
        assert (path / "metadata.yaml").is_file()
    got = read(path)
    assert {k: len(v) for k, v in got.items()} == {k: len(results) for k in got}
    for k, r in enumerate(results):
        t_ns = round(r.frame.t * 1e9)
        t, image = got["/tauframe/image"][k]
        assert t == t_ns and image.encoding == "mono8" and image.header.frame_id
        assert np.array_equal(image.data.reshape(image.height, image.width), r.frame.image)
        cmd = got["/tauframe/cmd_vel"][k][1]
        assert (cmd.twist.linear.x, cmd.twist.angular.z) == (
            r.decision.command.v,
            r.decision.command.u,
        )
        assert got["/tauframe/law"][k][1].data == r.decision.command.law
        assert got["/tauframe/phase"][k][1].data == r.decision.command.phase
        assert got["/tauframe/env"][k][1].data == r.decision.env
        tau = got["/tauframe/tau"][k][1]
        names = tau.layout.dim[1].label.split(",")
        assert tau.layout.dim[0].label == "tau,count" and names == list(r.readings)
        values, counts = tau.data.reshape(2, len(names))
        for name_, value, count in zip(names, values, counts, strict=False):
            expected = r.readings[name_].value
            assert count == r.readings[name_].count
            if expected is None:
                assert math.isnan(value)
            else:
                assert value == pytest.approx(expected, rel=1e-6)
        pose = got["/tauframe/pose"][k][1].pose
        assert r.frame.truth is not None
        assert pose.position.x == pytest.approx(r.frame.truth.x)
        yaw = 2 * math.atan2(pose.orientation.z, pose.orientation.w)
        assert yaw == pytest.approx(r.frame.truth.yaw)
    assert any(r.readings[n].value is not None for r in results for n in r.readings)


def test_record_refuses_existing_path(tmp_path: Path) -> None:
    (tmp_path / "x.mcap").write_bytes(b"")
    with pytest.raises(UserError, match=r"--record .*x.mcap: exists already"):
        Recorder(tmp_path / "x.mcap")
    with pytest.raises(UserError, match="does not exist"):
        Recorder(tmp_path / "no" / "y.mcap")


def test_record_cli_run_writes_a_readable_mcap(tmp_path: Path) -> None:
    from tauframe.cli import main

    demo = str(Path(__file__).resolve().parents[2] / "configs" / "demo.yaml")
    out = tmp_path / "rec.mcap"
    run = ["run", demo, "--max-frames", "5", "--quiet", "--record", str(out)]
    assert main([*run, "--out", str(tmp_path / "run")]) == 0
    got = read(out)
    assert len(got["/tauframe/image"]) == 5
    assert main([*run, "--out", str(tmp_path / "again")]) == 2  # the recording exists
    assert not (tmp_path / "again").exists()  # refused before the run directory is written
