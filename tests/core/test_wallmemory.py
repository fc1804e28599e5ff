"""Walls remembered in odometry bound the blind creep (tauframe/core/wallmemory.py),
and a wall seen across the image centre passes the one-sided class gate at once.
Both against single wall left, realistic, seed 4000: yawed at a wall whose part
straight ahead showed no features, the robot crept, or drove on the corridor law,
into it."""

from __future__ import annotations

import math

import pytest
from core.test_manoeuvre import BLIND, FPS, supervisor

from tauframe.core.types import Motion, RoiReading, WallFit
from tauframe.core.wallmemory import WallMemory


def slanted(distance_m: float, yaw: float, speed: float, side: float = 1.0) -> WallFit:
    """The fit of a wall on ``side`` at ``distance_m`` (perpendicular) that the robot
    is yawed ``yaw`` rad towards, sensed at ``speed``: the line sin(yaw) X +
    side cos(yaw) Y = distance in the robot frame (X ahead, Y left), so a = v p and
    b = -v q (tauframe.core.types.WallFit)."""
    p, q = math.sin(yaw) / distance_m, side * math.cos(yaw) / distance_m
    return WallFit(speed * p, -speed * q)


def seen(fit: WallFit, name: str = "r", tau: float = 9.0) -> dict[str, RoiReading]:
    return {name: RoiReading(name, tau, 20, fit)}


def test_wallmemory_room_is_the_straight_run_to_the_margin() -> None:
    mem = WallMemory(margin_m=0.5, keep_s=3.0)
    mem.move(0.0, 0.0, 0.0)
    mem.observe(0.0, seen(slanted(1.0, 0.3, 0.5)), 0.5)
    assert mem.room(0.0) == pytest.approx((1.0 - 0.5) / math.sin(0.3))
    mem.move(0.0, 1.0, 1.0)  # 1 m straight on: 1 m less
    assert mem.room(1.0) == pytest.approx((1.0 - 0.5) / math.sin(0.3) - 1.0)
    mem.move(-0.3, 0.0, 0.5)  # turned in place to run parallel: no bound
    assert mem.room(1.5) == math.inf
    mem.move(-0.6, 0.0, 0.5)  # turned away from it
    assert mem.room(2.0) == math.inf


def test_wallmemory_room_is_zero_within_the_margin() -> None:
    mem = WallMemory(margin_m=0.5, keep_s=3.0)
    mem.move(0.0, 0.0, 0.0)
    mem.observe(0.0, seen(slanted(0.45, 0.3, 0.5)), 0.5)
    assert mem.room(0.0) == 0.0


def test_wallmemory_keeps_only_walls_headed_into() -> None:
    mem = WallMemory(margin_m=0.5, keep_s=3.0)
    mem.move(0.0, 0.0, 0.0)
    along = {
        "fl": RoiReading("fl", 3.0, 30, slanted(1.5, 0.0, 1.0)),  # parallel: a = 0
        "fr": RoiReading("fr", 3.0, 30, slanted(1.5, 0.1, 1.0, side=-1.0)),  # 0.1 rad off
        "c": RoiReading("c", None, 3, slanted(2.0, 1.2, 1.0)),  # no value: not used
    }
    mem.observe(0.0, along, 1.0)
    assert mem.lines == {} and mem.room(0.0) == math.inf


def test_wallmemory_forgets_after_keep_s_or_without_a_heading() -> None:
    mem = WallMemory(margin_m=0.5, keep_s=3.0)
    mem.move(0.0, 0.0, 0.0)
    mem.observe(0.0, seen(slanted(1.0, 0.3, 0.5)), 0.5)
    assert mem.room(2.9) < math.inf
    assert mem.room(3.1) == math.inf
    mem.observe(3.1, {}, 0.5)
    assert mem.lines == {}
    mem.observe(3.2, seen(slanted(1.0, 0.3, 0.5)), 0.5)
    mem.move(None, 0.5, 0.1)  # the heading is no longer measured: nothing can be placed
    assert mem.lines == {} and mem.room(3.3) == math.inf


def test_wallmemory_room_from_a_pose_away_from_the_origin() -> None:
    """A right wall along y = -1 (odometry frame), seen from (cos 0.4, -sin 0.4) heading
    -0.4 rad at it: the fit is built from the world geometry rotated into the robot's
    frame, and the room is checked against the world frame's own distances."""
    mem, h, v = WallMemory(margin_m=0.3, keep_s=3.0), -0.4, 0.5
    mem.move(h, 0.0, 0.0)
    mem.move(h, 1.0, 1.0)  # 1 m along the heading
    x, y = math.cos(h), math.sin(h)
    assert (mem.x, mem.y) == pytest.approx((x, y))
    nx, ny, gap = 0.0, -1.0, y + 1.0  # the normal towards the wall, and its distance
    rx, ry = nx * math.cos(h) + ny * math.sin(h), -nx * math.sin(h) + ny * math.cos(h)
    fit = WallFit(v * rx / gap, -v * ry / gap)  # a = v p, b = -v q
    assert fit.side == -1.0 and fit.bearing == pytest.approx(0.4)
    mem.observe(1.0, seen(fit), v)
    closing = nx * math.cos(h) + ny * math.sin(h)
    assert mem.room(1.0) == pytest.approx((gap - 0.3) / closing)
    mem.move(h, 0.5, 1.0)  # 0.5 m on
    assert mem.room(2.0) == pytest.approx((gap - 0.3) / closing - 0.5)


def test_wallmemory_drops_a_line_after_a_turn_and_ignores_thin_fits() -> None:
    mem = WallMemory(margin_m=0.5, keep_s=3.0)
    mem.move(0.0, 0.0, 0.0)
    mem.observe(0.0, {"r": RoiReading("r", 9.0, 9, slanted(1.0, 0.3, 0.5))}, 0.5)
    assert mem.lines == {}  # 9 features: too few
    mem.observe(0.0, seen(slanted(1.0, 0.3, 0.5)), 0.5)
    mem.observe(0.1, seen(slanted(0.9, 0.3, 0.5)), 0.5)
    assert len(mem.lines) == 1  # the newest per ROI
    assert mem.room(0.1) == pytest.approx((0.9 - 0.5) / math.sin(0.3))
    mem.move(0.45, 0.0, 0.5)  # turning: still within 0.5 rad of where it was seen
    assert mem.room(0.6) < math.inf
    mem.move(0.55, 0.0, 0.1)  # past it: a corner turned, the line would cross the new leg
    assert mem.room(0.7) == math.inf


def test_supervisor_blind_creep_stops_short_of_a_remembered_wall() -> None:
    """A decision fits the wall 0.6 m off at 0.3 rad; the next two read only its far
    part (9 s, no fit), which alone leaves metres of free space; then blind. With a
    clearance of 0.05 m the creep goes on to the margin, less what was driven since."""

    def run(margin: float | None) -> tuple[float, float]:
        blind: dict[str, object] = {"action": "recover", "speed": 0.3, "clearance_m": 0.05}
        if margin is not None:
            blind["wall_margin_m"] = margin
        sup = supervisor(blind=blind, sense_act={"enabled": False})
        crept, after, dt = 0.0, 0.0, 1.0 / FPS
        for k in range(round(8.0 * FPS)):
            v = sup._v  # the speed this frame's readings are sensed at
            if k < 3:
                fit = slanted(0.6, 0.3, v) if k == 1 and v > 0 else None
                readings = {"r": RoiReading("r", 9.0, 20, fit)}
            else:
                readings = BLIND
            d = sup.step(k * dt, readings, Motion(yaw_rate=0.0))
            if d.env == "blind":
                crept += d.command.v * dt
            elif k >= 1:
                after += d.command.v * dt  # driven after the fitted decision
        return crept, after

    (without, _), (with_memory, after) = run(None), run(0.5)
    assert without > 2.0  # 9 s of free space at the sensed speed
    # 0.1 m of the margin left at 0.3 rad: (0.6 - 0.5) / sin(0.3) along the heading
    room = (0.6 - 0.5) / math.sin(0.3) - after - 0.05
    assert with_memory == pytest.approx(room, abs=0.3 / FPS + 1e-9)


def test_supervisor_across_view_passes_the_wall_gate() -> None:
    sup = supervisor(classify={"left": ["l", "fl"], "right": ["r", "fr"], "wall_windows": 3})
    plain = {"r": RoiReading("r", 6.0, 20, None)}
    across = {"r": RoiReading("r", 6.0, 20, slanted(0.8, 0.3, 0.5))}  # the left wall, in r
    thin = {"r": RoiReading("r", 6.0, 8, slanted(0.8, 0.3, 0.5))}  # on 8 features: noise
    mirrored = {"l": RoiReading("l", 6.0, 20, slanted(0.8, 0.3, 0.5, side=-1.0))}
    # each one-sided window follows a "corridor" one: the first of its run, so held
    # unless it is seen across
    cases = [
        ("wall_left", plain, "corridor"),
        ("wall_left", thin, "corridor"),
        ("wall_left", across, "wall_left"),
        ("wall_right", mirrored, "wall_right"),
        ("wall_right", plain, "corridor"),  # the ROIs' own side, no fit: held
        # both sides read (one_wall's view in a corridor): held as before
        ("wall_left", {**across, "l": RoiReading("l", 3.0, 20, None)}, "corridor"),
    ]
    for env, readings, expected in cases:
        assert sup._gate_wall("corridor") == "corridor"
        assert sup._gate_wall(env, readings) == expected
