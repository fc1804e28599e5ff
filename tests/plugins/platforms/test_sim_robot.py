"""The robots of the pybullet platform: exact unicycle steps, the dynamic skid-steer."""

from __future__ import annotations

import math

import numpy as np
import pytest
from tauframe.plugins.platforms.pybullet_sim.robot import SkidSteerConfig, Unicycle, unicycle_step


def analytic(x0: float, y0: float, th0: float, v: float, u: float, t: float) -> np.ndarray:
    """The closed-form solution of x' = v cos th, y' = v sin th, th' = u from t = 0."""
    th = th0 + u * t
    if u == 0.0:
        return np.array([x0 + v * t * math.cos(th0), y0 + v * t * math.sin(th0), th0])
    return np.array(
        [
            x0 + v / u * (math.sin(th) - math.sin(th0)),
            y0 - v / u * (math.cos(th) - math.cos(th0)),
            th,
        ]
    )


def rk4(x: float, y: float, th: float, v: float, u: float, t: float, n: int) -> np.ndarray:
    """An independent numerical integration of the same ODE."""
    s = np.array([x, y, th])
    h = t / n

    def f(s: np.ndarray) -> np.ndarray:
        return np.array([v * math.cos(s[2]), v * math.sin(s[2]), u])

    for _ in range(n):
        k1 = f(s)
        k2 = f(s + h / 2 * k1)
        k3 = f(s + h / 2 * k2)
        k4 = f(s + h * k3)
        s = s + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return s


@pytest.mark.parametrize("u", [0.0, 0.4, -1.3, 1e-12])
def test_unicycle_step_matches_analytic_solution(u: float) -> None:
    x0, y0, th0, v = 0.3, -1.2, 0.7, 0.8
    pose = (x0, y0, th0)
    dt = 1 / 15
    for _ in range(45):  # 3 s in frame steps
        pose = unicycle_step(*pose, v, u, dt)
    expect = analytic(x0, y0, th0, v, 0.0 if abs(u) < 1e-9 else u, 45 * dt)
    assert np.allclose(pose, expect, atol=1e-12)
    assert np.allclose(pose, rk4(x0, y0, th0, v, u, 3.0, 3000), atol=1e-9)


def test_unicycle_arc_stays_on_its_circle() -> None:
    """At constant (v, u) the robot moves on a circle of radius v / u: the exact step
    keeps it there to rounding, where Euler steps would spiral outwards."""
    v, u = 1.0, 0.5
    pose = (0.0, 0.0, 0.0)
    centre = np.array([0.0, v / u])  # left of the start, for a left turn
    for _ in range(1000):
        pose = unicycle_step(*pose, v, u, 0.1)
        assert abs(math.dist(pose[:2], centre) - v / u) < 1e-9


def test_unicycle_state_reports_the_last_step() -> None:
    robot = Unicycle(1.0, 2.0, math.pi / 2)
    st = robot.state()
    assert np.allclose(st.velocity, 0.0) and np.allclose(st.omega, 0.0)
    robot.step(0.5, -0.2, 0.1)
    st = robot.state()
    heading = np.array([math.cos(st.yaw), math.sin(st.yaw), 0.0])
    assert np.allclose(st.velocity, 0.5 * heading)
    assert st.omega[2] == pytest.approx(-0.2)
    assert np.allclose(st.R[:, 0], heading)
    assert not robot.in_contact([1, 2, 3])


@pytest.mark.sim
@pytest.mark.parametrize(("friction", "track_factor"), [("pyramid", 1.5), ("cone", 2.0)])
def test_skid_steer_drives_and_turns_with_the_commanded_sign(
    friction: str, track_factor: float
) -> None:
    """The default body (pyramid friction, track factor 1.5) and the one every
    skid-steer figure before 2026-12-24 used (cone, 2.0)."""
    from tauframe.plugins.platforms.pybullet_sim.renderer import connect

    conn = connect("tiny", False)
    try:
        p = conn.client
        p.setGravity(0, 0, -9.81)
        plane = p.createCollisionShape(p.GEOM_PLANE)
        p.createMultiBody(0, plane, -1, [0, 0, 0])
        from tauframe.plugins.platforms.pybullet_sim.robot import SkidSteer

        cfg = SkidSteerConfig(friction_model=friction, track_factor=track_factor)  # type: ignore[arg-type]
        robot = SkidSteer(p, cfg, 0.0, 0.0, 0.0, visible=False)
        for _ in range(30):  # settle on the floor, then 2 s straight at 0.5 m/s
            robot.step(0.0, 0.0, 1 / 30)
        for _ in range(60):
            robot.step(0.5, 0.0, 1 / 30)
        st = robot.state()
        assert 0.7 < st.x < 1.05, st  # wheel slip and acceleration: a bit short of 1 m
        assert abs(st.y) < 0.05 and abs(st.yaw) < 0.05
        rates = []
        for _ in range(90):  # 3 s on a left arc commanded at 0.5 rad/s
            before = robot.state().yaw
            robot.step(0.5, 0.5, 1 / 30)
            rates.append((robot.state().yaw - before) * 30)
        assert 0.0 < rates[0] < 0.25, rates  # skid-to-turn: the body first sticks
        if friction == "pyramid":
            # measured: 0.10 rad/s in the first frame, 0.71 by the sixth, then
            # oscillating about the commanded rate (0.44-0.75; mean 0.57 over the 3 s;
            # with the wheel links' old order, fl rl fr rr: 0.64, 0.32-0.69, 0.48)
            assert rates[5] > 0.4, rates
            assert 0.4 < float(np.mean(rates)) < 0.6, rates
        else:
            # the cone (pybullet's default) creeps: 0.07 rad/s to 0.7 over the 3 s
            # (mean 0.34; the same both ways)
            assert rates[5] < 0.25, rates
            assert 0.35 < float(np.mean(rates[-10:])) < 0.8, rates
            assert float(np.mean(rates)) < 0.45, rates
        for _ in range(30):
            robot.step(0.5, -0.5, 1 / 30)
        assert robot.state().omega[2] < 0.2  # reversing the command reverses the turn
    finally:
        conn.close()


@pytest.mark.sim
def test_skid_steer_turns_the_same_both_ways() -> None:
    """A mirrored command gives a mirrored motion: the body has no handedness. With
    its wheel links in the order fl, rl, fr, rr it had one (pybullet solves contacts
    in link order): a right turn in place at 0.5 rad/s got 1.49 rad in 4 s against
    the left's 1.97, and drifted 0.19 m sideways."""
    from tauframe.plugins.platforms.pybullet_sim.renderer import connect
    from tauframe.plugins.platforms.pybullet_sim.robot import SkidSteer

    def drive(v: float, u: float) -> tuple[float, float, float]:
        conn = connect("tiny", False)
        try:
            p = conn.client
            p.setGravity(0, 0, -9.81)
            p.createMultiBody(0, p.createCollisionShape(p.GEOM_PLANE), -1, [0, 0, 0])
            robot = SkidSteer(p, SkidSteerConfig(), 0.0, 0.0, 0.0, visible=False)
            for _ in range(15):
                robot.step(v, 0.0, 1 / 15)
            s0, turned = robot.state(), 0.0
            for _ in range(60):  # 4 s
                before = robot.state().yaw
                robot.step(v, u, 1 / 15)
                turned += (robot.state().yaw - before + math.pi) % (2 * math.pi) - math.pi
            st = robot.state()
            return turned, st.x - s0.x, st.y - s0.y
        finally:
            conn.close()

    for v, u in ((0.0, 0.5), (0.5, 0.5), (1.0, 0.3)):
        (left, lx, ly), (right, rx, ry) = drive(v, u), drive(v, -u)
        assert left > 0.5 * u * 4.0 and right < -0.5 * u * 4.0, (v, u, left, right)
        assert abs(left + right) < 0.05 * abs(left), (v, u, left, right)  # the same amount
        assert abs(lx - rx) < 0.05 and abs(ly + ry) < 0.05, (v, u, lx, ly, rx, ry)  # mirrored
    # in place, the body stays where it was
    _, dx, dy = drive(0.0, -0.5)
    assert math.hypot(dx, dy) < 0.06, (dx, dy)
