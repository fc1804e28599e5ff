"""sim-bridge: a simulated robot on the ROS 2 wire, driven by `tauframe run` over DDS."""

from __future__ import annotations

import json
import subprocess
import sys
import threading
from pathlib import Path
from typing import Any

import pytest
import yaml

pytest.importorskip("cyclonedds")

from support.ros import LOOPBACK, ROOT, child_env, domain_id, robot_topics

from tauframe.config.model import validate
from tauframe.core.pipeline import Pipeline
from tauframe.errors import ConfigError, UserError
from tauframe.extend.registry import Registry
from tauframe.ros.simbridge import Bridge, sim_platform

SYNTHETIC = {"type": "synthetic", "frames": 24, "width": 320, "height": 240, "fps": 30.0}


def robot_config(sim: dict[str, Any] | None, domain: int, **platform: Any) -> dict[str, Any]:
    return {
        "platform": {
            "type": "jackal",
            "domain_id": domain,
            "dds": LOOPBACK,
            "topics": robot_topics(),
            "hfov_deg": 70.0,
            "cmd_type": "twist_stamped",
            "end_after_idle_s": 1.0,
            "sim": sim,
            **platform,
        },
        "rois": {"type": "paper5", "min_count": 3},
        "supervisor": {"redetect": {"max_features": 300, "min_tracks": 50}},
    }


def test_simbridge_closed_loop_in_process(registry: Registry) -> None:
    """Bridge and robot in one process (two participants): every frame answered once."""
    config = validate(robot_config(SYNTHETIC, domain_id()), registry, "test")
    wire, sim = sim_platform(config, registry, "test")
    bridge = Bridge(wire, sim, connect_timeout_s=10.0)
    out: dict[str, Any] = {}
    thread = threading.Thread(target=lambda: out.update(bridge.run()))
    thread.start()
    pipeline = Pipeline(config, registry)
    results: list[Any] = []
    n = pipeline.run(results.append)
    thread.join(timeout=20)
    assert not thread.is_alive()
    assert n == 24 and out["frames_published"] == 24
    assert out["commands"] == 24 and out["command_timeouts"] == 0 and not out["robot_lost"]
    assert [r.frame.t for r in results] == pytest.approx([k / 30.0 for k in range(24)])
    # the synthetic camera flies straight at 1 m/s: odometry and IMU said so on the wire
    last = results[-1].frame
    assert last.truth is not None and last.truth.v_forward == pytest.approx(1.0)
    assert last.omega == pytest.approx([0.0, 0.0, 0.0])
    assert pipeline.platform.metrics()["frames_received"] == 24


def test_simbridge_rejects_configs_it_cannot_bridge(registry: Registry) -> None:
    not_robot = validate({"platform": SYNTHETIC}, registry, "c.yaml")
    with pytest.raises(
        UserError, match=r"needs a ROS 2 robot platform \(jackal\), not 'synthetic'"
    ):
        sim_platform(not_robot, registry, "c.yaml")
    no_sim = validate(robot_config(None, 1), registry, "c.yaml")
    with pytest.raises(ConfigError, match=r"c\.yaml: platform\.sim: sim-bridge needs"):
        sim_platform(no_sim, registry, "c.yaml")
    typo = validate(robot_config({"type": "synthtic"}, 1), registry, "c.yaml")
    with pytest.raises(
        ConfigError,
        match=r"platform\.sim\.type: unknown platform 'synthtic'; did you mean 'synthetic'",
    ):
        sim_platform(typo, registry, "c.yaml")
    bad = validate(robot_config({**SYNTHETIC, "frames": -1, "colour": 1}, 1), registry, "c.yaml")
    with pytest.raises(ConfigError) as err:
        sim_platform(bad, registry, "c.yaml")
    text = "\n".join(err.value.problems)
    assert "c.yaml: platform.sim.frames" in text and "c.yaml: platform.sim.colour" in text


def _run_both(
    config: Path, tmp: Path, domain: int, timeout_s: float
) -> tuple[dict[str, Any], dict[str, Any]]:
    """`tauframe run` and `tauframe sim-bridge` as separate processes on loopback."""
    tauframe = str(Path(sys.executable).parent / "tauframe")
    sets = ["--set", f"platform.domain_id={domain}"]
    robot = subprocess.Popen(
        [tauframe, "run", str(config), *sets, "--out", str(tmp / "run"), "--quiet"],
        cwd=ROOT, env=child_env(), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip
    bridge = subprocess.Popen(
        [tauframe, "sim-bridge", str(config), *sets, "--out", str(tmp / "sim.json"), "--quiet"],
        cwd=ROOT, env=child_env(), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip
    try:
        b_out, _ = bridge.communicate(timeout=timeout_s)
        r_out, _ = robot.communicate(timeout=15)
    finally:
        for p in (robot, bridge):
            if p.poll() is None:
                p.kill()
                p.communicate()
    assert bridge.returncode == 0, b_out
    assert robot.returncode == 0, r_out
    sim = json.loads((tmp / "sim.json").read_text())
    summary = json.loads((tmp / "run" / "summary.json").read_text())
    return sim, summary


@pytest.mark.slow
def test_simbridge_separate_processes_synthetic(tmp_path: Path) -> None:
    config = tmp_path / "robot.yaml"
    config.write_text(yaml.safe_dump(robot_config({**SYNTHETIC, "frames": 40}, 0)))
    sim, summary = _run_both(config, tmp_path, domain_id(2), 60)
    assert sim["frames_published"] == 40 and sim["commands"] == 40
    assert sim["command_timeouts"] == 0
    assert summary["frames"] == 40 and summary["frames_received"] == 40
    assert summary["commands_sent"] == 40


@pytest.mark.slow
@pytest.mark.sim
def test_simbridge_pybullet_corridor_progress_without_collision(
    registry: Registry, tmp_path: Path
) -> None:
    names = registry.names("platform")
    if "pybullet" not in names:
        pytest.skip(f"platform 'pybullet' is not registered (platforms: {', '.join(names)})")
    sim, summary = _run_both(ROOT / "configs" / "jackal_dds.yaml", tmp_path, domain_id(3), 300)
    assert not sim["collided"], sim
    assert sim["path_length_m"] > 3.0, sim
    assert sim["command_timeouts"] <= 2
    assert summary["commands_sent"] >= sim["frames_published"] - 2
