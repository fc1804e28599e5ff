"""The gaze law (tauframe/core/gaze.py): cancelling the body's yaw rate, recentring
at the soft limit and between manoeuvres, and which frames' flow to discard."""

from __future__ import annotations

from typing import Any, ClassVar

import pytest
from pydantic import BaseModel, ConfigDict
from tauframe.plugins.platforms.synthetic import SyntheticPlatform

from tauframe.config.gaze import GazeConfig
from tauframe.config.model import validate
from tauframe.core.gaze import Gaze
from tauframe.core.pipeline import FrameResult, Pipeline
from tauframe.core.types import CameraAim, Command, ControlState, Motion, Readings
from tauframe.errors import ConfigError
from tauframe.extend.hookspecs import hookimpl
from tauframe.extend.manager import build_plugin_manager
from tauframe.extend.registry import Registry, build_registry

DT = 0.1


def _drive(
    gaze: Gaze, us: list[float], slip: float = 1.0, pan0: float = 0.0
) -> list[tuple[float, str, bool, float]]:
    """Frames at DT with an ideal joint that does what the gaze asked; the body turns
    at ``slip`` x the u of the previous frame (what a gyro measures over the step)."""
    pan, u_prev, out = pan0, 0.0, []
    for k, u in enumerate(us):
        motion = Motion(yaw_rate=slip * u_prev, pan=pan)
        discard = gaze.observe(k * DT, motion)
        aim, mode = gaze.aim(k * DT, Command(0.5, u), motion)
        out.append((aim.rate, mode, discard, pan))
        pan += aim.rate * DT
        u_prev = u
    return out


def test_gaze_cancels_the_commanded_turn_and_corrects_a_measured_slip() -> None:
    got = _drive(Gaze(GazeConfig(enabled=True, source="command")), [0.2] * 10)
    assert [r for r, *_ in got] == pytest.approx([-0.2] * 10)  # kinematic: exact
    assert all(m == "stabilise" and not d for _, m, d, _ in got)
    slipping = _drive(Gaze(GazeConfig(enabled=True, source="auto")), [0.2] * 10, slip=0.6)
    # the first frame only has the command; from the second the gyro's slip corrects it
    assert slipping[0][0] == pytest.approx(-0.2)
    assert [r for r, *_ in slipping[2:]] == pytest.approx([-0.12] * 8)
    late = _drive(Gaze(GazeConfig(enabled=True)), [0.2] * 4)  # the default: the gyro
    assert [r for r, *_ in late] == pytest.approx([0.0, -0.2, -0.2, -0.2])  # a frame late
    assert GazeConfig().source == "motion"


def test_gaze_recentres_past_its_range_and_discards_the_frames_that_saw_it() -> None:
    cfg = GazeConfig(enabled=True, source="command", range_rad=0.3, recentre_rate_rad_s=1.0)
    got = _drive(Gaze(cfg), [0.5] * 12)  # the camera reaches -0.3 rad after 0.6 s
    modes = [m for _, m, _, _ in got]
    first = modes.index("recentre")
    assert got[first][3] < -0.3  # past the range: recentred, although the body turns
    assert got[first][0] == pytest.approx(1.0)  # stops cancelling, comes back at 1 rad/s
    # the frame after each recentring step is discarded, no other
    assert [d for _, _, d, _ in got] == [False] + [m == "recentre" for m in modes[:-1]]
    # it keeps recentring all the way back to the centre, not only to the range
    assert modes[first : first + 3] == ["recentre"] * 3


def test_gaze_recentres_between_manoeuvres_without_overshoot() -> None:
    cfg = GazeConfig(enabled=True, settle_s=0.3, recentre_rate_rad_s=1.0, handling="derotate")
    got = _drive(Gaze(cfg), [0.0] * 10, pan0=0.15)
    modes = [m for _, m, _, _ in got]
    assert modes[:3] == ["stabilise"] * 3  # straight for less than settle_s: held
    assert modes[3:5] == ["recentre"] * 2
    assert got[3][0] == pytest.approx(-1.0) and got[4][0] == pytest.approx(-0.5)
    assert got[5][3] == pytest.approx(0.0, abs=1e-12) and modes[5:] == ["hold"] * 5
    assert not any(d for _, _, d, _ in got)  # derotate: nothing discarded


def test_gaze_target_angle_is_the_encoder_plus_the_rate() -> None:
    gaze = Gaze(GazeConfig(enabled=True))
    gaze.observe(0.0, Motion(pan=0.1))
    aim, _ = gaze.aim(0.0, Command(0.5, 0.0), None)
    assert aim.angle is None  # no interval known yet: a rate only
    gaze.observe(0.1, Motion(pan=0.1))
    aim, _ = gaze.aim(0.1, Command(0.5, 0.3), None)
    assert aim.rate == pytest.approx(-0.3) and aim.angle == pytest.approx(0.1 - 0.03)
    assert gaze.pan == pytest.approx(0.1)


class _Aimed(SyntheticPlatform):
    """The synthetic camera on an imaginary pan joint: remembers the aims it got."""

    name: ClassVar[str] = "aimed"
    pan_joint: ClassVar[bool] = True
    last: ClassVar[_Aimed | None] = None

    def __init__(self, config: Any) -> None:
        super().__init__(config)
        self.aims: list[CameraAim] = []
        _Aimed.last = self

    def aim(self, aim: CameraAim) -> None:
        self.aims.append(aim)


class _TurningConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class _Turning:
    name: ClassVar[str] = "turning"
    Config: ClassVar[type[BaseModel]] = _TurningConfig
    seen: ClassVar[list[float | None]] = []

    def __init__(self, config: _TurningConfig) -> None:
        self.config = config

    def rois(self) -> set[str]:
        return set()

    def command(self, readings: Readings, state: ControlState) -> Command:
        _Turning.seen.append(state.extras.get("camera_pan"))
        return Command(0.3, 0.125, self.name, state.phase)


class _Plugin:
    @hookimpl
    def register_controllers(self, register: Any) -> None:
        register(_Turning)

    @hookimpl
    def register_platforms(self, register: Any) -> None:
        register(_Aimed)


def _config(reg: Registry, platform: str) -> Any:
    data = {
        "platform": {"type": platform, "frames": 6, "width": 160, "height": 120},
        "controllers": {"t": {"type": "turning"}},
        "supervisor": {"sense_act": {"enabled": False}, "rules": [{"when": "any", "use": "t"}]},
        "gaze": {"enabled": True, "source": "command"},
    }
    return validate(data, reg, "g.yaml")


def test_pipeline_aims_the_camera_and_passes_its_pan_to_the_laws() -> None:
    reg = build_registry(build_plugin_manager(plugins=[("test-gaze", _Plugin())]))
    got: list[FrameResult] = []
    assert Pipeline(_config(reg, "aimed"), reg, "g.yaml").run(got.append) == 6
    plat = _Aimed.last
    assert plat is not None and len(plat.aims) == 6
    assert [a.rate for a in plat.aims] == [-r.decision.command.u for r in got]  # cancelled
    assert sum(r.decision.command.u == 0.125 for r in got) >= 4
    assert all(r.gaze is not None and r.gaze.mode == "stabilise" for r in got)
    assert set(_Turning.seen) == {0.0}  # no encoder here: the gaze's pan, 0
    with pytest.raises(ConfigError, match=r"g.yaml: gaze.enabled: the platform has no camera pan"):
        Pipeline(_config(reg, "synthetic"), reg, "g.yaml").run()


def test_continuous_window_decides_on_the_median_of_its_readings() -> None:
    from tauframe.core.types import RoiReading
    from tauframe.core.window import ReadingWindow

    w = ReadingWindow(0.2)
    values = [5.0, 0.6, 5.2, None, 5.4]  # one outlier, one frame without a reading
    got = [
        w.add(k * 0.1, {"c": RoiReading("c", v, 8 if v is not None else 2)})
        for k, v in enumerate(values)
    ]
    # a window of 0.2 s holds three frames: once it is full, the outlier does not decide
    assert [g["c"].value for g in got] == pytest.approx([5.0, 2.8, 5.0, 2.9, 5.3])
    assert got[2]["c"].count == 8
    raw = {"c": RoiReading("c", 0.6, 8)}
    assert ReadingWindow(0.0).add(0.0, raw) is raw  # off: this frame's own


def test_gaze_in_a_corner_recentres_and_turns_with_the_body() -> None:
    """Class 'turn': no cancelling, the camera swings back to the body's heading and
    then turns with it; follow_k leaves the turn law's u alone."""
    gaze = Gaze(GazeConfig(enabled=True, source="command", recentre_rate_rad_s=1.0))
    gaze.observe(0.0, Motion(pan=0.25))
    gaze.observe(0.1, Motion(pan=0.25))
    aim, mode = gaze.aim(0.1, Command(0.5, 0.8), None, "turn")
    assert (aim.rate, mode) == (pytest.approx(-1.0), "recentre")
    assert gaze.steer(Command(0.5, 0.8), "turn").u == 0.8
    assert gaze.steer(Command(0.5, 0.8), "corridor").u == pytest.approx(0.8 + 0.25)
    gaze.observe(0.2, Motion(pan=0.0))
    aim, mode = gaze.aim(0.2, Command(0.5, 0.8), None, "turn")
    assert (aim.rate, mode) == (0.0, "turn")
    aim, mode = gaze.aim(0.3, Command(0.5, 0.8), None, "corridor")
    assert (aim.rate, mode) == (pytest.approx(-0.8), "stabilise")


def test_continuous_window_min_fraction_drops_a_roi_seen_in_one_frame() -> None:
    """A central ROI read in one frame of the window (a few features near the FOE) is
    no reading with min_fraction 0.5; the median of the frames that have one holds."""
    from tauframe.core.types import RoiReading
    from tauframe.core.window import ReadingWindow

    loose, strict = ReadingWindow(0.4), ReadingWindow(0.4, min_fraction=0.5)
    c_values = [None, None, 0.6, None, None, None]  # one frame in six sees the centre
    l_values = [4.4, 4.5, None, 4.3, 4.6, 4.4]  # a side ROI seen in five of six
    for k, (c, lv) in enumerate(zip(c_values, l_values, strict=True)):
        frame = {"c": RoiReading("c", c, 5 if c else 2), "l": RoiReading("l", lv, 15)}
        a, b = loose.add(k / 15, frame), strict.add(k / 15, frame)
    assert a["c"].value == pytest.approx(0.6)  # one frame's outlier decides: "turn"
    assert b["c"].value is None
    assert b["l"].value == pytest.approx(4.4)
    assert a["l"].value == b["l"].value


def test_gaze_in_a_corner_with_turn_camera_stabilise_keeps_cancelling() -> None:
    """turn_camera: stabilise: in class 'turn' the camera still cancels the body's
    yaw (no recentring on entry), follow_k leaves the turn law's u alone, and the
    camera recentres only past range_rad."""
    cfg = GazeConfig(enabled=True, source="command", range_rad=0.3, turn_camera="stabilise")
    gaze = Gaze(cfg)
    pan, modes, rates = 0.05, [], []  # off centre: 'body' would recentre first
    for k in range(8):
        gaze.observe(k * DT, Motion(pan=pan))
        assert gaze.steer(Command(0.5, 0.8), "turn").u == 0.8
        aim, mode = gaze.aim(k * DT, Command(0.5, 0.8), None, "turn")
        modes.append(mode)
        rates.append(aim.rate)
        pan += aim.rate * DT
    first = modes.index("recentre")
    assert modes[:first] == ["stabilise"] * first and first == 5  # 0.05 - 5 x 0.08 < -0.3
    assert rates[:first] == pytest.approx([-0.8] * first)


def test_supervisor_continuous_window_needs_min_fraction_of_frames() -> None:
    """Continuous control with window_s: the supervisor's window takes the sense
    window's min_fraction, so one frame's central outlier does not classify a turn."""
    from tauframe.plugins.controllers.tau_balancing import TauBalancing, TauBalancingConfig
    from tauframe.plugins.controllers.turn import Turn, TurnConfig

    from tauframe.config.settings import SupervisorConfig
    from tauframe.core.supervisor import Supervisor
    from tauframe.core.types import RoiReading

    def envs(min_fraction: float) -> list[str]:
        sides = {"left": ["l", "fl"], "right": ["r", "fr"], "centre": "c"}
        cfg = SupervisorConfig.model_validate(
            {
                "classify": {**sides, "turn_tau_s": 4.0},
                "rules": [{"when": "corridor", "use": "b"}, {"when": "turn", "use": "t"}],
                "sense_act": {"enabled": False, "window_s": 0.4, "min_fraction": min_fraction},
            }
        )
        laws = {"b": TauBalancing(TauBalancingConfig(v=1.0)), "t": Turn(TurnConfig())}
        sup, out = Supervisor(cfg, laws), []
        for k in range(8):
            c = 0.6 if k == 2 else None  # the centre seen in one frame only
            taus = {"fl": 3.0, "l": 4.5, "c": c, "r": 4.6, "fr": 3.1}
            readings = {n: RoiReading(n, v, 30 if v else 2) for n, v in taus.items()}
            out.append(sup.step(k / 15, readings).env)
        return out

    assert "turn" in envs(0.0)  # the one frame's 0.6 s decides
    assert envs(0.5) == ["corridor"] * 8


def test_gaze_act_phase_recentre_returns_between_windows_and_stabilises_in_them() -> None:
    """``act_phase: recentre``: act frames bring the camera back to the body (no
    overshoot, nothing flagged: sense/act does not use them), sense frames cancel."""
    cfg = GazeConfig(enabled=True, source="command", act_phase="recentre", recentre_rate_rad_s=2.0)
    gaze, pan, out = Gaze(cfg), 0.0, []
    phases = ["sense"] * 4 + ["act"] * 3 + ["sense"] * 2
    for k, phase in enumerate(phases):
        motion = Motion(yaw_rate=0.3, pan=pan)
        discard = gaze.observe(k * DT, motion)
        aim, mode = gaze.aim(k * DT, Command(0.5, 0.3, "balance", phase), motion)
        out.append((mode, discard, pan, aim.rate))
        pan += aim.rate * DT
    assert [m for m, *_ in out[:4]] == ["stabilise"] * 4
    assert [r for *_, r in out[:4]] == pytest.approx([-0.3] * 4)
    assert out[4][2] == pytest.approx(-0.12)  # 0.4 s at -0.3 rad/s
    assert out[4][0] == "recentre" and out[4][3] == pytest.approx(1.2)  # -0.12 in one step
    assert out[5][2] == pytest.approx(0.0) and out[5][0] == "turn" and out[5][3] == 0.0
    assert not any(d for _, d, _, _ in out)
    assert out[7][0] == "stabilise" and out[7][3] == pytest.approx(-0.3)
