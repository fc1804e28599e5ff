"""Injected faults: what each does to the stream, and the guarantees that hold under
them (finite, saturated commands; the blind fallback; the stall watchdog; recovery)."""

from __future__ import annotations

import dataclasses
import itertools
import math
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from tauframe.plugins.platforms.synthetic import SyntheticPlatform

from tauframe.config.model import validate
from tauframe.config.settings import FaultsConfig
from tauframe.core.faults import Faults, FaultyFlow, FaultyPlatform
from tauframe.core.pipeline import FrameResult, Pipeline
from tauframe.core.synthetic import PlaneScene
from tauframe.core.types import Command, Frame, RoiReading
from tauframe.errors import ConfigError
from tauframe.extend.hookspecs import hookimpl
from tauframe.extend.manager import build_plugin_manager
from tauframe.extend.registry import Registry, build_registry

ROOT = Path(__file__).resolve().parents[2]
MAX_U, V = 0.2, 0.5
SCENE = PlaneScene(width=160, height=120, hfov_rad=math.radians(70.0), fps=30.0, seed=1)


class Recording(SyntheticPlatform):
    """The synthetic platform, remembering every command with the platform time of the
    last frame it had produced when the command came."""

    name: ClassVar[str] = "recording"

    def __init__(self, config: Any) -> None:
        super().__init__(config)
        self.log: list[tuple[float, Command]] = []
        self.entered = self.exited = 0
        self._t = math.nan

    def __enter__(self) -> Recording:
        self.entered += 1
        return self

    def __exit__(self, *exc: Any) -> None:
        self.exited += 1

    def frames(self) -> Iterator[Frame]:
        for frame in super().frames():
            self._t = frame.t
            yield frame

    def apply(self, command: Command) -> None:
        super().apply(command)
        self.log.append((self._t, command))


class RecordingPlugin:
    @hookimpl
    def register_platforms(self, register: Any) -> None:
        register(Recording)


@pytest.fixture(scope="module")
def reg() -> Registry:
    return build_registry(build_plugin_manager(plugins=[("recording", RecordingPlugin())]))


def pipeline(reg: Registry, faults: dict[str, Any], **over: Any) -> Pipeline:
    data: dict[str, Any] = {
        "seed": 3,
        "platform": {
            "type": "recording",
            "frames": over.pop("frames", 90),
            "width": 160,
            "height": 120,
            "fps": 30,
            "yaw_rate": 0.4,  # asymmetric flow: the law turns, into its saturation
            "lateral_speed": 0.3,
        },
        "rois": {"type": "paper5", "min_count": 3},
        "controllers": {
            "balance": {
                "type": "tau_balancing",
                "v": V,
                "max_u": MAX_U,
                "pairs": [
                    {"left": "fl", "right": "fr", "k": 5},
                    {"left": "l", "right": "r", "k": 5},
                ],
            }
        },
        "supervisor": {
            "redetect": {"max_features": 150, "min_tracks": 40},
            "rules": [{"when": "any", "use": "balance"}],
            **over.pop("supervisor", {}),
        },
        "faults": faults,
    }
    return Pipeline(validate(data, reg, "test"), reg)


def run(p: Pipeline) -> tuple[list[FrameResult], Recording]:
    got: list[FrameResult] = []
    p.run(got.append)
    inner = p.platform.inner if isinstance(p.platform, FaultyPlatform) else p.platform
    assert isinstance(inner, Recording)
    return got, inner


def transform_all(config: dict[str, Any], frames: list[Frame], seed: int = 0) -> list[Frame]:
    faults = Faults(FaultsConfig.model_validate(config), seed)
    return [out for f in frames for out in faults.transform(f)]


@pytest.fixture(scope="module")
def frames() -> list[Frame]:
    return list(SCENE.frames(60))


# --- what each fault does ------------------------------------------------------------


def test_faults_none_configured_leaves_the_stages_unwrapped(reg: Registry) -> None:
    p = pipeline(reg, {})
    assert isinstance(p.platform, Recording)
    assert not isinstance(p.tracker.flow, FaultyFlow)
    assert "faults" not in p.platform.metrics()


def test_faults_drop_is_seeded_and_independent_of_other_faults(frames: list[Frame]) -> None:
    kept = [f.index for f in transform_all({"drop": {"p": 0.5}}, frames, seed=1)]
    assert 15 <= len(kept) <= 45  # binomial(60, 0.5): 6 sigma
    assert kept == [f.index for f in transform_all({"drop": {"p": 0.5}}, frames, seed=1)]
    assert kept != [f.index for f in transform_all({"drop": {"p": 0.5}}, frames, seed=2)]
    with_blank = transform_all({"drop": {"p": 0.5}, "blank": {"p": 0.5}}, frames, seed=1)
    assert [f.index for f in with_blank] == kept  # its own random stream


def test_faults_window_limits_a_fault_in_platform_time(frames: list[Frame]) -> None:
    late = [dataclasses.replace(f, t=f.t + 100.0) for f in frames]  # a recording's clock
    out = transform_all({"blank": {"start_s": 0.5, "stop_s": 1.0}}, late)
    blank = [round(f.t - 100.0, 6) for f in out if f.image.max() == 0]
    assert blank == [round(i / 30, 6) for i in range(15, 30)]


def test_faults_duplicates_stale_and_repeat(frames: list[Frame]) -> None:
    stale = transform_all({"duplicate": {"p": 0.5}}, frames)
    assert [f.t for f in stale] == [f.t for f in frames]  # same clock, old pictures
    old = [k for k in range(1, 60) if np.array_equal(stale[k].image, frames[k - 1].image)]
    assert 10 <= len(old) <= 50
    repeat = transform_all({"duplicate": {"p": 0.5, "mode": "repeat"}}, frames)
    times = [f.t for f in repeat]
    assert len(repeat) - 60 == sum(a == b for a, b in itertools.pairwise(times)) > 10


def test_faults_jitter_keeps_times_strictly_increasing(frames: list[Frame]) -> None:
    out = transform_all({"jitter": {"std_s": 0.05}}, frames)  # 1.5 frame intervals
    times = np.array([f.t for f in out])
    assert (np.diff(times) > 0).all()
    moved = np.abs(times - np.array([f.t for f in frames]))
    assert moved.max() <= 0.45 / 30 + 1e-12 and np.count_nonzero(moved) > 40


def test_faults_image_faults_change_the_pixels_as_configured(frames: list[Frame]) -> None:
    f = frames[10:11]
    base = f[0].image.astype(float)
    noisy = transform_all({"noise": {"std": 20}}, f)[0].image.astype(float)
    assert np.std(noisy - base) == pytest.approx(20, rel=0.15)
    blurred = transform_all({"blur": {"sigma_px": 3}}, f)[0].image.astype(float)
    assert np.var(np.diff(blurred, axis=1)) < 0.3 * np.var(np.diff(base, axis=1))
    patch = transform_all({"occlusion": {"x0": 0.25, "y0": 0.5, "x1": 0.5, "y1": 1, "value": 7}}, f)
    assert (patch[0].image[60:120, 40:80] == 7).all()
    assert np.array_equal(patch[0].image[:60], f[0].image[:60])
    black = transform_all({"blank": {}}, f)[0].image
    assert black.dtype == np.uint8 and black.shape == (120, 160) and black.max() == 0
    steps = transform_all({"exposure": {"gain": 0.5, "period_s": 0.2}}, frames[:12])
    means = [s.image.mean() / o.image.mean() for s, o in zip(steps, frames[:12], strict=True)]
    assert means[:6] == pytest.approx([1.0] * 6) and means[6:] == pytest.approx([0.5] * 6, abs=0.01)


def test_faults_stall_swallows_a_span_of_platform_time(frames: list[Frame]) -> None:
    out = transform_all({"stall": {"start_s": 0.5, "duration_s": 0.5}}, frames)
    assert [f.index for f in out] == [*range(15), *range(30, 60)]


def test_faults_flow_corruption_marks_nan_and_inf_valid(reg: Registry) -> None:
    p = pipeline(reg, {"flow": {"p": 0.5}}, frames=20)
    got, _ = run(p)
    counts = p.platform.metrics()["faults"]
    tracked = sum(r.n_tracks for r in got[:-1])  # points handed to the flow stage
    assert counts["flow_frames_corrupted"] == 19
    assert counts["flow_points_corrupted"] == pytest.approx(0.5 * tracked, rel=0.15)
    for r in got:  # the tracker dropped every corrupted point: all that is left is finite
        assert np.isfinite(r.flow.points).all() and np.isfinite(r.tau.tau).all()


def test_faults_wrapper_forwards_context_facts_and_metrics(reg: Registry) -> None:
    p = pipeline(reg, {"noise": {"std": 3}}, frames=5)
    _, inner = run(p)
    assert (inner.entered, inner.exited) == (1, 1)
    assert p.platform.facts() == inner.facts()
    assert p.platform.metrics()["commands"] == inner.commands == 5
    assert p.platform.metrics()["faults"]["noised"] == 5
    assert getattr(p.platform, "total_frames") == 5  # noqa: B009 - forwarded, not declared


def test_faults_config_errors_name_the_field(reg: Registry) -> None:
    for bad, expected in [
        ({"drop": {"p": 1.5}}, "faults.drop.p: must be less than or equal to 1"),
        ({"blank": {"start_s": 2, "stop_s": 1}}, "faults.blank: stop_s (1.0) must be greater"),
        ({"stall": {"start_s": 1}}, "faults.stall.duration_s: required field is missing"),
        ({"watchdog_s": 0}, "faults.watchdog_s: must be greater than 0"),
        ({"occlusion": {"x0": 0.5, "x1": 0.5}}, "faults.occlusion: patch needs x0 < x1"),
    ]:
        with pytest.raises(ConfigError, match=re.escape(expected)):
            pipeline(reg, bad)


# --- guarantees -----------------------------------------------------------------------

STRONG: dict[str, dict[str, Any]] = {
    "drop": {"drop": {"p": 0.7}},
    "duplicate stale": {"duplicate": {"p": 0.7}},
    "duplicate repeat": {"duplicate": {"p": 0.7, "mode": "repeat"}},
    "jitter": {"jitter": {"std_s": 0.05}},
    "exposure": {"exposure": {"gain": 3.0, "period_s": 0.3}},
    "blur": {"blur": {"sigma_px": 6}},
    "noise": {"noise": {"std": 60}},
    "occlusion": {"occlusion": {"x0": 0.0, "y0": 0.0, "x1": 0.9, "y1": 0.9}},
    "blank": {"blank": {"p": 0.5}},
    "stall": {"stall": {"start_s": 1.0, "duration_s": 1.0}},
    "flow nan": {"flow": {"p": 0.9, "value": "nan"}},
    "flow inf": {"flow": {"p": 0.9, "value": "inf"}},
}


@pytest.mark.parametrize("name", sorted(STRONG))
def test_faults_commands_stay_finite_and_saturated(name: str, reg: Registry) -> None:
    p = pipeline(reg, STRONG[name])
    got, inner = run(p)
    assert inner.log and got
    for _, cmd in inner.log:
        assert math.isfinite(cmd.v) and math.isfinite(cmd.u)
        assert abs(cmd.u) <= MAX_U and 0.0 <= cmd.v <= V
    struck = {k: v for k, v in p.platform.metrics()["faults"].items() if not k.startswith("fr")}
    assert any(v > 0 for k, v in struck.items() if k != "watchdog_stops"), struck


def test_faults_the_law_saturates_without_faults(reg: Registry) -> None:
    """The guarantee above is not vacuous: this scene drives u into its limit."""
    _, inner = run(pipeline(reg, {}))
    assert max(abs(c.u) for _, c in inner.log) == pytest.approx(MAX_U)


BLANK_STOP = 2.6  # blank frames from 1.0 s: longer than two sense/act cycles


def blind_then_back(
    reg: Registry, action: str
) -> tuple[list[FrameResult], list[tuple[float, Command]]]:
    p = pipeline(
        reg,
        {"blank": {"start_s": 1.0, "stop_s": BLANK_STOP}},
        frames=135,
        supervisor={"blind": {"action": action, "speed": 0.1}, "dwell_s": 0.0},
    )
    got, inner = run(p)
    return got, inner.log


@pytest.mark.parametrize("action", ["stop", "slow"])
def test_faults_blank_frames_make_the_supervisor_blind(action: str, reg: Registry) -> None:
    """Within two sense/act cycles: the supervisor decides once per cycle, and the
    decision after the blank began still averages a sense window of good frames."""
    got, log = blind_then_back(reg, action)
    cycle = 0.4 + 0.25
    blind_frames = [r for r in got if 1.0 <= r.frame.t < BLANK_STOP]
    assert all(r.n_tracks == 0 for r in blind_frames)
    assert all(v.value is None for r in blind_frames for v in r.readings.values())
    during = [c for t, c in log if 1.0 + 2 * cycle <= t < BLANK_STOP]
    assert during and all(c.law == "blind" for c in during)
    # the plane was under a second away just before the blank (issue 12: "slow" used
    # to creep on into it); it stops now, and "slow" creeps only after free readings
    before = [v.value for r in got if 0.6 <= r.frame.t < 1.0 for v in r.readings.values()]
    assert min(v for v in before if v is not None) < 1.0
    assert all(c.v == 0.0 and c.u == 0.0 for c in during)


def test_faults_pipeline_recovers_when_good_frames_return(reg: Registry) -> None:
    got, log = blind_then_back(reg, "stop")
    valid = [sum(v.value is not None for v in r.readings.values()) for r in got]
    before = min(valid[15:30])  # over the 0.5 s before the blank, and after it
    after = [r for r in got if r.frame.t >= BLANK_STOP]
    assert after[0].redetected and after[0].n_tracks >= 40  # features found again at once
    assert after[1].n_tracks >= 40 and len(after[1].flow) >= 40  # and tracked
    k = got.index(after[2])
    assert min(valid[k : k + 15]) >= before >= 2  # as many ROIs read tau as before the blank
    for r in after[2:]:
        assert all(math.isfinite(v.value) for v in r.readings.values() if v.value is not None)
    back = [c.law for t, c in log if t >= BLANK_STOP + 2 * 0.65]  # by the decision after next
    assert back and all(law == "balance" for law in back)


@pytest.mark.parametrize("watchdog_s", [0.2, 0.5])
def test_faults_stall_watchdog_zeroes_the_command_within_its_timeout(
    watchdog_s: float, reg: Registry
) -> None:
    p = pipeline(reg, {"stall": {"start_s": 1.0, "duration_s": 1.0}, "watchdog_s": watchdog_s})
    got, inner = run(p)
    last_before = max(r.frame.t for r in got if r.frame.t < 1.0)
    stops = [(t, c) for t, c in inner.log if c.law == "watchdog"]
    assert stops, "no watchdog command"
    first = stops[0][0]
    # the old command drove the robot from the last frame until the first stop
    assert first - last_before <= watchdog_s + 1e-9
    assert first - last_before > watchdog_s - 2 / 30  # and not much earlier
    assert all(c.v == 0.0 and c.u == 0.0 for _, c in stops)
    swallowed_after_stop = [t for t in np.arange(31, 60) / 30 if t >= first - 1e-9]
    assert len(stops) == len(swallowed_after_stop)  # one stop per swallowed frame
    # frames flow again: the first has no flow yet (blind), the law is back within 0.2 s
    assert "balance" in [c.law for t, c in inner.log if 2.0 <= t < 2.2]
    assert p.platform.metrics()["faults"]["watchdog_stops"] == len(stops)


@pytest.mark.sim
def test_faults_stall_watchdog_stops_the_pybullet_robot(registry: Registry) -> None:
    """Closed loop: without the watchdog the robot would drive on blind for the whole
    1.5 s stall; with it, it moves at most v * watchdog_s after the last frame."""
    if "pybullet" not in registry.names("platform"):
        pytest.skip("the pybullet platform is not registered")
    from tauframe.config.model import load

    overrides = [
        "platform.max_time_s=3.5",
        "faults.stall={start_s: 1.0, duration_s: 1.5}",
        "faults.watchdog_s=0.5",
    ]
    config: Any = load(ROOT / "configs" / "corridor.yaml", registry, overrides)
    p = Pipeline(config, registry)
    got: list[FrameResult] = []
    p.run(got.append)
    before = max((r for r in got if r.frame.t < 1.0), key=lambda r: r.frame.t)
    after = min((r for r in got if r.frame.t >= 2.5), key=lambda r: r.frame.t)
    assert before.decision.command.v > 0.5  # it was driving when the camera died
    tb, ta = before.frame.truth, after.frame.truth
    assert tb is not None and ta is not None and tb.x is not None and ta.x is not None
    moved = math.hypot(ta.x - tb.x, (ta.y or 0.0) - (tb.y or 0.0))
    assert 0.3 < moved <= before.decision.command.v * 0.5 + 0.02
    assert getattr(ta, "speed", None) == pytest.approx(0.0, abs=1e-6)  # stopped, not drifting
    assert p.platform.metrics()["faults"]["watchdog_stops"] > 10
    assert got[-1].frame.t > 3.0  # and it carries on when frames return


# --- hypothesis: any readings, a bounded command -------------------------------------------

reading_value = st.none() | st.floats(allow_nan=True, allow_infinity=True) | st.floats(-1e9, 1e9)


@pytest.fixture(scope="module")
def supervisor_pipeline(registry: Registry) -> Pipeline:
    data = {
        "platform": {"type": "synthetic", "frames": 5},
        "controllers": {
            "balance": {"type": "tau_balancing", "v": 0.5, "max_u": 0.4},
            "wall": {"type": "single_wall", "roi": "fl", "v": 0.4, "max_u": 0.3},
            "turn": {"type": "turn", "v": 0.25, "max_u": 0.7},
        },
        "supervisor": {
            "rules": [
                {"when": "any", "use": "balance"},
                {"when": "wall_left", "use": "wall"},
                {"when": "turn", "use": "turn"},
            ],
            "classify": {"imbalance": 0.5, "jump": 0.5},
            "blind": "slow",
        },
    }
    return Pipeline(validate(data, registry, "test"), registry)


@settings(
    max_examples=150,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(
    steps=st.lists(
        st.tuples(
            st.floats(0.0, 0.3),
            st.fixed_dictionaries(
                {
                    n: st.tuples(reading_value, st.integers(-5, 10**6))
                    for n in ("fl", "l", "c", "r", "fr")
                }
            ),
        ),
        min_size=1,
        max_size=25,
    )
)
def test_faults_supervisor_command_is_finite_and_saturated_for_any_readings(
    steps: list[tuple[float, dict[str, tuple[float | None, int]]]], supervisor_pipeline: Pipeline
) -> None:
    from tauframe.core.supervisor import Supervisor

    sup = Supervisor(supervisor_pipeline.supervisor.config, supervisor_pipeline.controllers)
    limits = {"balance": (0.5, 0.4), "wall": (0.4, 0.3), "turn": (0.25, 0.7), "blind": (0.1, 0.0)}
    t = 0.0
    for dt, raw in steps:
        t += dt
        readings = {n: RoiReading(n, v, c) for n, (v, c) in raw.items()}
        cmd = sup.step(t, readings).command
        assert math.isfinite(cmd.v) and math.isfinite(cmd.u)
        v_max, u_max = limits.get(cmd.law, (0.0, 0.0))
        assert 0.0 <= cmd.v <= v_max and abs(cmd.u) <= u_max, cmd


def test_faults_counts_reach_summary_json(tmp_path: Path) -> None:
    import json

    from tauframe.cli import main

    cfg = tmp_path / "f.yaml"
    cfg.write_text(
        "platform: {type: synthetic, frames: 45, width: 160, height: 120}\n"
        "rois: {type: paper5, min_count: 3}\n"
        "faults:\n  drop: {p: 0.3}\n  stall: {start_s: 0.5, duration_s: 0.5}\n  noise: {std: 5}\n"
    )
    out = tmp_path / "run"
    assert main(["run", str(cfg), "--out", str(out), "--quiet", "--no-plots"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    faults = summary["faults"]
    assert set(faults) == {
        "stalled", "dropped", "noised", "frames_in", "frames_out", "watchdog_stops"
    }  # fmt: skip
    assert faults["frames_in"] == 45 and faults["stalled"] == 15
    assert faults["frames_out"] == summary["frames"] == 45 - 15 - faults["dropped"]
    assert faults["noised"] == summary["frames"] and faults["watchdog_stops"] > 0
    assert summary["commands"] == summary["frames"] + faults["watchdog_stops"]
