"""The blind fallback's creeps stop on a frame that sees the way ahead within
``clearance_m``: a probe begun 0.05 m from a box's face crept on into it
(open_box, seed 6105: l = 1.12 s at 0.3 m/s, 0.34 m)."""

from __future__ import annotations

import pytest
from core.test_manoeuvre import BLIND, FPS, SIDES, drive, rd, supervisor
from core.test_wrong_way import blind_fallback

from tauframe.core.supervisor import Supervisor
from tauframe.core.types import Command, RoiReading

# features everywhere, no tau yet: what a rotation in place sees on a textured face
VIEW = {n: RoiReading(n, None, 40) for n in ("fl", "l", "c", "r", "fr")}


def probe_at(ahead_m: float | None) -> list[Command]:
    """Rotate blind for 2 s, come to a view with features (the probe starts), then a
    second of frames whose inner ROIs see ``ahead_m`` ahead (None: no tau)."""
    fb = blind_fallback(None)

    def at(t: float, readings: object, ahead: float | None) -> Command:
        return fb.command(
            t, "act", readings, heading=0.5 * t, last_seen=None, turning=None,  # type: ignore[arg-type]
            turned_to=1.0, room_m=0.0, ahead_m=ahead,
        )  # fmt: skip

    out = [at(k / FPS, BLIND, None) for k in range(round(2.0 * FPS))]
    out.append(at(2.0, VIEW, None))
    out += [at(2.0 + k / FPS, VIEW, ahead_m) for k in range(1, round(FPS))]
    return out


def test_blind_probe_stops_on_a_view_that_is_close_ahead() -> None:
    near = probe_at(0.17)
    assert near[round(2.0 * FPS)].v > 0.0  # the probe began (features, no tau)
    after = near[round(2.0 * FPS) + 1 :]
    assert all(c.v == 0.0 and c.u > 0.0 for c in after)  # rotates on, never creeps on
    far = probe_at(2.0)  # what it measures is farther than clearance_m: it creeps on
    assert all(c.v > 0.0 and c.u == 0.0 for c in far[round(2.0 * FPS) :])
    unmeasured = probe_at(None)
    assert all(c.v > 0.0 for c in unmeasured[round(2.0 * FPS) :])


def slow(classify: dict[str, object]) -> Supervisor:
    return supervisor(
        blind={"action": "slow", "speed": 0.3}, sense_act={"enabled": False}, classify=classify
    )


def test_blind_slow_creep_stops_when_the_way_ahead_is_near() -> None:
    """Free readings (3 m ahead) allow a creep; a frame sensed creeping straight on
    whose left inner ROI reads 1.7 s (0.5 m at 0.3 m/s) stops it for good, not only
    for the next frame (sensed standing, that one measures nothing). Too few features
    in all to classify (``min_features``), the frames are still blind."""
    classify = {**SIDES, "turn_tau_s": 4.0, "min_features": 40}
    free = rd(3.0, 3.2, None, 3.1, 3.0)
    close = rd(None, 1.7, None, None, None)  # 30 features, all in l
    frames = drive(slow(classify), [(free, 0.5), (BLIND, 0.5), (close, 0.5)], None)
    creep = [d.command for t, d, _ in frames if 0.5 <= t < 1.0]
    assert creep and all(c.law == "blind" and c.v == 0.3 for c in creep)
    late = [d for t, d, _ in frames if t >= 1.0]
    assert late and all(d.env == "blind" and d.command.v == 0.0 for d in late)
    # without the near reading it creeps on: 2 m of room, 0.3 m in that second
    on = drive(slow(classify), [(free, 0.5), (BLIND, 1.0)], None)
    assert all(d.command.v == 0.3 for t, d, _ in on if t >= 0.5)


def test_blind_fallback_slow_creep_needs_the_way_ahead_clear() -> None:
    fb = blind_fallback(None)
    fb.config = fb.config.model_copy(
        update={"blind": fb.config.blind.model_copy(update={"action": "slow"})}
    )

    def at(ahead: float | None) -> Command:
        return fb.command(
            0.0, "act", BLIND, heading=0.0, last_seen=None, turning=None, turned_to=None,
            room_m=3.0, ahead_m=ahead,
        )  # fmt: skip

    assert at(None).v > 0.0 and at(2.0).v > 0.0
    assert at(0.5) == Command(0.0, 0.0, "blind", "act")


def test_blind_creep_measures_only_after_three_straight_commands() -> None:
    """The first frames after turning carry the turn in their flow (1-2.5 s read where
    the truth was 19-50 s): a near reading there does not stop the creep; from the
    third straight command on, it does."""
    classify = {**SIDES, "turn_tau_s": 4.0, "min_features": 40}
    free = rd(3.0, 3.2, None, 3.1, 3.0)  # the balance law turns a little on these
    close = rd(None, 1.7, None, None, None)
    frames = drive(slow(classify), [(free, 0.5), (close, 1.0)], None)
    blind = [d.command for _, d, _ in frames if d.env == "blind"]
    assert [c.v for c in blind[:4]] == [0.3, 0.3, 0.3, 0.0]
    assert all(c.v == 0.0 for c in blind[3:])


def creep_m(window: list[dict[str, RoiReading]]) -> float:
    """How far a ``slow`` blind fallback creeps after two sense/act cycles whose
    windows repeat ``window`` frame by frame, then 6 s blind."""
    classify = {**SIDES, "turn_tau_s": 1.0}
    sup = supervisor(blind={"action": "slow", "speed": 0.3, "clearance_m": 0.5}, classify=classify)
    parts = [(window[k % len(window)], 1.0 / FPS) for k in range(round(1.3 * FPS))]
    frames = drive(sup, [*parts, (BLIND, 6.0)], None)
    return sum(d.command.v / FPS for t, d, _ in frames if t >= 1.3 and d.env == "blind")


def test_blind_creep_room_is_the_nearest_the_window_saw_not_its_median() -> None:
    near, far = rd(None, 1.5, None, 1.6, None), rd(None, 12.0, None, 12.5, None)
    steady_near = creep_m([near])
    assert steady_near > 0.0
    # a sparse face read near and far by turns: the median says far, the room is near
    assert creep_m([near, far, far]) == pytest.approx(steady_near, abs=0.3 / FPS + 1e-9)
    assert creep_m([far]) > steady_near + 1.0
