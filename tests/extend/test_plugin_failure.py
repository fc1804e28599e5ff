"""A plugin whose stage raises mid-run is named (issue 14): the CLI's last line says
which stage of which plugin, not "internal error"; summary.json records it too."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, ClassVar

import pytest
from pydantic import BaseModel, ConfigDict

from tauframe.cli import main
from tauframe.core.types import Command, ControlState, Readings
from tauframe.extend import manager
from tauframe.extend.hookspecs import Register, hookimpl
from tauframe.extend.manager import build_plugin_manager
from tauframe.extend.registry import build_registry

ROOT = Path(__file__).resolve().parents[2]


class Cfg(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Flaky:
    name: ClassVar[str] = "flaky"
    Config: ClassVar[type[BaseModel]] = Cfg

    def __init__(self, config: Cfg) -> None:
        self.calls = 0

    def rois(self) -> set[str]:
        return set()

    def command(self, readings: Readings, state: ControlState) -> Command:
        self.calls += 1
        if self.calls == 3:
            return helper_that_breaks()
        return Command(0.5, 0.0, "flaky")


def helper_that_breaks() -> Command:
    raise ZeroDivisionError("division by zero")


class Plugin:
    @hookimpl
    def register_controllers(self, register: Register) -> None:
        register(Flaky)


def test_plugin_raising_mid_run_is_named(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    registry = build_registry(build_plugin_manager(plugins=[("acme-flaky", Plugin())]))
    monkeypatch.setattr(manager, "load_registry", lambda: registry)
    cfg = tmp_path / "c.yaml"
    cfg.write_text(
        "platform: {type: synthetic, frames: 6, width: 160, height: 120}\n"
        "controllers: {go: {type: flaky}}\n"
        "supervisor: {sense_act: {enabled: false}, blind: {action: slow, speed: 0.5}}\n"
    )
    args: list[Any] = ["run", str(cfg), "--out", str(tmp_path / "o"), "--quiet", "--no-plots"]
    assert main(args) == 1
    err = capsys.readouterr().err.splitlines()
    assert "ZeroDivisionError: division by zero" in err  # the traceback, for its author
    assert err[-1].startswith("tauframe: error in controller 'flaky' of plugin 'acme-flaky'")
    assert "a bug in that plugin" in err[-1] and "internal error" not in err[-1]
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["error"] == "ZeroDivisionError: division by zero"
    assert summary["error_stage"] == (
        "controller 'flaky' of plugin 'acme-flaky' (not from an installed distribution)"
    )
