"""The paper's Fig. 5 experiment: the scripted controller, and perceived against
geometric tau of a wall patch with and without sense/act (configs/experiments)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from tauframe.plugins.controllers import scripted
from tauframe.plugins.controllers.scripted import Scripted, ScriptedConfig

from tauframe.analysis.plots import tau_errors, tau_pairs
from tauframe.config.model import dump, load
from tauframe.config.settings import SupervisorConfig
from tauframe.core.pipeline import Pipeline
from tauframe.core.supervisor import Supervisor
from tauframe.core.types import ControlState
from tauframe.errors import ConfigError
from tauframe.extend.manager import build_plugin_manager
from tauframe.extend.registry import Registry, build_registry
from tauframe.io.runlog import RunLog
from tauframe.testing import check_stage

ROOT = Path(__file__).resolve().parents[2]
BASE = ROOT / "configs" / "experiments" / "sense_act_tau_base.yaml"
SCRIPT = [{"until_s": 1.0, "u": 0.0}, {"until_s": 2.0, "u": -0.3}, {"until_s": 3.0, "u": 0.5}]


@pytest.fixture(scope="module")
def reg() -> Registry:
    # by its entry-point name: works before and after the entry point is installed
    return build_registry(build_plugin_manager(plugins=[("tauframe-scripted", scripted)]))


def test_scripted_turns_by_platform_time() -> None:
    law = Scripted(ScriptedConfig.model_validate({"v": 0.4, "max_u": 0.4, "steps": SCRIPT}))
    u = {t: law.command({}, ControlState(t=t)).u for t in (0.0, 0.99, 1.0, 1.5, 2.5, 3.0, 9.0)}
    assert u == {0.0: 0.0, 0.99: 0.0, 1.0: -0.3, 1.5: -0.3, 2.5: 0.4, 3.0: 0.0, 9.0: 0.0}
    assert law.command({}, ControlState(t=9.0)).v == 0.4  # after: straight on
    stop = Scripted(ScriptedConfig.model_validate({"steps": SCRIPT, "after": "stop"}))
    assert stop.command({}, ControlState(t=3.0)).v == 0.0
    assert law.rois() == set()
    check_stage("controller", Scripted)
    with pytest.raises(ValueError, match=r"until_s must increase"):
        ScriptedConfig.model_validate({"steps": [{"until_s": 2.0}, {"until_s": 2.0}]})


def test_scripted_under_sense_act_turns_only_while_acting() -> None:
    law = Scripted(ScriptedConfig.model_validate({"steps": [{"until_s": 10.0, "u": 0.2}]}))
    rules = [{"when": "blind", "use": "s"}, {"when": "any", "use": "s"}]  # no ROIs: blind
    sup = Supervisor(SupervisorConfig.model_validate({"rules": rules}), {"s": law})
    got = [sup.step(k / 20, {}).command for k in range(26)]  # 1.3 s: two 0.65 s cycles
    assert {c.u for c in got if c.phase == "sense"} == {0.0}
    assert {c.u for c in got if c.phase == "act"} == {0.2}
    assert sum(c.phase == "act" for c in got) == 10  # 0.25 s of act per cycle at 20 Hz


def test_fig5_sweep_and_base_configs_validate(reg: Registry) -> None:
    config: Any = load(BASE, reg)
    Pipeline.check_only(config, reg, str(BASE))
    assert config.controllers["script"].v == 0.5 and not config.supervisor.sense_act.enabled
    with pytest.raises(
        ConfigError,
        match=r"controllers.script.steps.1: .*until_s must increase"
        r"|until_s must increase",
    ):
        load(BASE, reg, ["controllers.script.steps.1.until_s=1.0"])


def _run(reg: Registry, tmp_path: Path, sets: list[str]) -> dict[str, Any]:
    config: Any = load(
        BASE, reg, [*sets, "platform.max_time_s=7.0", f"platform.cache_dir={tmp_path}"]
    )
    out = tmp_path / (
        "gaze" if "gaze.enabled=true" in sets else "sa" if "true" in " ".join(sets) else "cont"
    )
    pipeline = Pipeline(config, reg, str(BASE))
    log = RunLog(out, dump(config), config.rois, config.run.flush_s)
    try:
        pipeline.run(log)
    finally:
        log.close(dict(pipeline.platform.facts()), dict(pipeline.platform.metrics()), 0)
    return tau_errors(tau_pairs(out, "left"))


@pytest.mark.sim
def test_fig5_sense_act_keeps_the_perceived_tau_of_the_patch(
    reg: Registry, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(ROOT)  # the world file path is relative to the repository root
    cont = _run(reg, tmp_path, ["supervisor.sense_act.enabled=false"])
    sa = _run(reg, tmp_path, ["supervisor.sense_act.enabled=true"])
    # straight motion: |r| / |dr/dt| is the geometric tau, either way
    assert cont["straight"] < 0.05 and sa["straight"] < 0.05
    # turning adds rotational flow that |r| / |dr/dt| reads as approach: tau far too low
    assert cont["turning"] > 0.4 and sa["turning"] > 0.2
    # what the law uses under sense/act (sense frames) stays right through the turns,
    # where continuous control's every frame is wrong while it turns
    assert sa["sense"] < 0.05 and cont["all"] > 4 * sa["sense"]


STABILISED = [
    "supervisor.sense_act.enabled=false",
    "platform.camera.pan.enabled=true",
    "gaze.enabled=true",
    "gaze.source=command",
    "gaze.follow_k=0.0",
    "tau.centre=foe",
    "tau.foe.smoothing=1.0",
]


@pytest.mark.sim
def test_fig5_stabilised_camera_keeps_tau_while_the_body_turns(
    reg: Registry, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Issue 15's headline: the same scripted turns at 0.15 rad/s, steered on every
    frame, the camera on a pan joint the gaze turns against the body; tau from the
    focus of expansion (the body's translation is off the stabilised camera's axis).
    Measured 1.9 % (seeds 0-2: 1.6-2.1 %) against 58.7 % with a fixed camera."""
    monkeypatch.chdir(ROOT)
    got = _run(reg, tmp_path, STABILISED)
    assert got["turning"] < 0.05 * 0.8  # the 5 %, with a margin
    assert got["straight"] < 0.03 and got["frames"] > 90
