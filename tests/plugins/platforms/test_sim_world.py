"""World geometry of the pybullet platform (plain 2-D, no rendering): walls, corners,
goal line, centring, collisions and world files."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from tauframe.plugins.platforms.pybullet_sim.episode import Episode
from tauframe.plugins.platforms.pybullet_sim.worlds import (
    Wall,
    World,
    WorldConfig,
    build_world,
    centre_polyline,
)

from tauframe.errors import ConfigError, DataError


def test_world_corridor_faces_are_half_a_width_from_the_centre_line() -> None:
    world = build_world(WorldConfig(kind="corridor", width_m=3.85, length_m=12.0))
    assert len(world.walls) == 2
    for x in np.linspace(-1.5, 15.5, 9):
        assert world.wall_distance(float(x), 0.0) == pytest.approx(3.85 / 2)
    assert world.wall_distance(3.0, 1.0) == pytest.approx(3.85 / 2 - 1.0)
    assert world.wall_distance(3.0, 3.85 / 2 + 0.05) == 0.0  # inside the slab
    assert world.goal == ((12.0, 3.85 / 2), (12.0, -3.85 / 2))


@pytest.mark.parametrize("kind", ["L", "S", "U", "Z"])
@pytest.mark.parametrize("turn", ["left", "right"])
def test_world_turning_corridor_keeps_its_width_along_the_centre_line(kind: str, turn: str) -> None:
    cfg = WorldConfig(kind=kind, turn=turn, width_m=3.0)
    world = build_world(cfg)
    assert world.centreline is not None
    pts = np.array(world.centreline)
    for i in range(len(pts) - 1):
        for s in np.linspace(0.0, 1.0, 11):
            p = pts[i] + s * (pts[i + 1] - pts[i])
            # a mitred corner: the centre line is never nearer a wall than half a width,
            # and at each corner vertex exactly half a width from both inner faces
            assert world.wall_distance(*p) >= 1.5 - 1e-9
    assert world.wall_distance(*pts[1]) == pytest.approx(1.5)


def test_world_l_turn_direction_and_goal() -> None:
    left = build_world(WorldConfig(kind="L", turn="left", segments_m=[10.0, 8.0]))
    right = build_world(WorldConfig(kind="L", turn="right", segments_m=[10.0, 8.0]))
    assert left.centreline is not None and right.centreline is not None
    assert left.centreline[-1] == pytest.approx((10.0, 8.0))
    assert right.centreline[-1] == pytest.approx((10.0, -8.0))
    assert left.crossed_goal((9.0, 7.9), (9.1, 8.1))
    assert not left.crossed_goal((9.0, 7.0), (9.1, 7.5))
    assert not left.crossed_goal((15.0, 7.9), (15.0, 8.1))  # beyond the goal segment


def test_world_straight_offset_skips_the_corners() -> None:
    world = build_world(WorldConfig(kind="L", width_m=3.0, segments_m=[10.0, 8.0]))
    assert world.straight_offset(4.0, 0.4) == pytest.approx(0.4)  # left of the line: +
    assert world.straight_offset(4.0, -0.4) == pytest.approx(-0.4)
    assert world.straight_offset(9.0, 0.0) is None  # within a width of the corner
    assert world.straight_offset(9.6, 5.0) == pytest.approx(0.4)  # second leg, heading +y


def test_world_segments_must_match_the_kind() -> None:
    with pytest.raises(ConfigError, match=r"segments_m: a S corridor has 3 straight parts"):
        build_world(WorldConfig(kind="S", segments_m=[5.0, 5.0]))


def test_world_single_wall_and_open_box() -> None:
    wall = build_world(WorldConfig(kind="single_wall", wall_side="right", wall_distance_m=1.2))
    assert wall.wall_distance(0.0, 0.0) == pytest.approx(1.2)
    assert wall.straight_offset(5.0, -0.3) == pytest.approx(-0.3)
    box = build_world(
        WorldConfig(kind="open_box", box_m=(1.0, 2.0), box_at=(6.0, 0.0), hall_m=None)
    )
    assert len(box.walls) == 4
    assert box.wall_distance(4.0, 0.0) == pytest.approx(1.5)  # 2 m to the centre, 0.5 m half
    assert box.wall_distance(6.0, 0.0) == pytest.approx(0.4)  # a hollow box of 4 slabs
    assert box.centreline is None and box.straight_offset(1.0, 1.0) is None


def _rect(w: Wall) -> tuple[float, float, float, float]:
    """An axis-aligned slab's footprint: x0, x1, y0, y1."""
    (ax, ay), (bx, by), h = w.a, w.b, w.thickness / 2
    if ay == by:
        return min(ax, bx), max(ax, bx), ay - h, ay + h
    return ax - h, ax + h, min(ay, by), max(ay, by)


def _overlap(a: tuple[float, ...], b: tuple[float, ...]) -> float:
    dx = min(a[1], b[1]) - max(a[0], b[0])
    dy = min(a[3], b[3]) - max(a[2], b[2])
    return max(dx, 0.0) * max(dy, 0.0)


def test_world_open_box_stands_in_a_hall_by_default() -> None:
    box = build_world(WorldConfig(kind="open_box"))  # 1 m box at (6, 0.5), hall 8 m wide
    boxes, hall = box.walls[:4], box.walls[4:]
    assert len(hall) == 4 and all(w.face == 1 for w in hall) and all(w.face == -1 for w in boxes)
    assert box.wall_distance(0.0, 3.5) == pytest.approx(0.5)  # the hall's left wall face
    assert box.wall_distance(0.0, -3.0) == pytest.approx(1.0)
    assert box.wall_distance(23.5, 0.0) == pytest.approx(0.5)  # 4 m past the goal line
    assert box.wall_distance(-1.5, 0.0) == pytest.approx(0.5)  # 2 m behind the start
    assert box.wall_distance(4.0, 0.5) == pytest.approx(1.5)  # the box as before
    assert box.goal == ((20.0, -4.0), (20.0, 4.0))
    # the hall's slabs meet at the corners without overlapping (no z-fighting faces)
    rects = [_rect(w) for w in hall]
    assert all(
        _overlap(a, b) == pytest.approx(0.0) for i, a in enumerate(rects) for b in rects[i + 1 :]
    )
    assert sum(_overlap(r, (23.9, 24.2, 3.9, 4.2)) for r in rects) == pytest.approx(
        0.1 * 0.2 + 0.1 * 0.1
    )
    bare = build_world(WorldConfig(kind="open_box", hall_m=None))
    assert len(bare.walls) == 4 and bare.wall_distance(0.0, 3.5) > 3.0


def test_world_open_box_outside_its_hall_is_refused() -> None:
    with pytest.raises(
        ConfigError, match=r"box_at: the box .* must lie inside the hall: \|y\| < 2 m"
    ):
        build_world(WorldConfig(kind="open_box", hall_m=4.0, box_at=(6.0, 1.8)))
    with pytest.raises(ConfigError, match=r"box_at: .* -2 < x < 24 m"):
        build_world(WorldConfig(kind="open_box", box_at=(24.0, 0.0)))


def test_world_polyline_turns_by_the_given_angles() -> None:
    pts = centre_polyline([1.0, 1.0, 1.0], [math.pi / 2, -math.pi / 2])
    assert np.allclose(pts, [(0, 0), (1, 0), (1, 1), (2, 1)])


def test_world_file_is_loaded_and_bad_files_are_named(tmp_path: Path) -> None:
    good = tmp_path / "w.yaml"
    good.write_text(
        "walls: [[0, 1, 10, 1], [0, -1, 10, -1]]\nstart: [0.5, 0, 0]\n"
        "goal: [[9, 1], [9, -1]]\ncentreline: [[0, 0], [10, 0]]\nwidth_m: 2\n"
    )
    world = build_world(WorldConfig(file=str(good), wall_thickness_m=0.2))
    assert world.kind == "file" and world.start == (0.5, 0.0, 0.0)
    assert world.wall_distance(5.0, 0.0) == pytest.approx(0.9)
    bad = tmp_path / "bad.yaml"
    bad.write_text("walls: [[0, 1, 10]]\nstart: [0, 0, 0]\ngoal: [[9, 1], [9, -1]]\n")
    with pytest.raises(DataError, match=r"bad.yaml: walls: expected Nx4 finite numbers"):
        build_world(WorldConfig(file=str(bad)))
    bad.write_text("walls: [[0, 1, 10, 1]]\nstart: [0, 0, 0]\n")
    with pytest.raises(DataError, match=r"bad.yaml: goal: required key is missing"):
        build_world(WorldConfig(file=str(bad)))
    bad.write_text("walls: [[0, 1, 10, 1]]\nstart: [0, 0, 0]\ngoal: [[9, 1], [9, -1]]\nx: 1\n")
    with pytest.raises(DataError, match=r"unknown key 'x'"):
        build_world(WorldConfig(file=str(bad)))
    with pytest.raises(DataError, match=r"platform.world.file: .*missing.yaml: no such"):
        build_world(WorldConfig(file=str(tmp_path / "missing.yaml")))


def _episode(world: World, radius: float = 0.3) -> Episode:
    ep = Episode(world, radius)
    ep.start(*world.start[:2])
    return ep


def test_episode_collision_when_closer_than_the_radius() -> None:
    world = build_world(WorldConfig(kind="corridor", width_m=2.0, length_m=10.0))
    ep = _episode(world)
    assert ep.move((0.0, 0.0), (1.0, 0.6), 0.1) is None  # 0.4 m from the wall
    assert ep.move((1.0, 0.6), (1.1, 0.75), 0.2) == "collision"  # 0.25 m < 0.3 m
    m = ep.metrics()
    assert m["collided"] and not m["success"]
    assert m["min_wall_distance_m"] == pytest.approx(0.25)
    path = math.hypot(1.0, 0.6) + math.hypot(0.1, 0.15)
    assert m["path_length_m"] == pytest.approx(path, abs=1e-4)


def test_episode_goal_centring_and_speed() -> None:
    world = build_world(WorldConfig(kind="corridor", width_m=3.0, length_m=4.0))
    ep = Episode(world, 0.3)
    ep.start(0.0, 0.1)
    ys = [0.1, -0.1, 0.1, -0.1, 0.1]
    xs = [0.0, 1.0, 2.0, 3.0, 4.1]
    for i in range(1, 5):
        outcome = ep.move((xs[i - 1], ys[i - 1]), (xs[i], ys[i]), 0.5 * i)
    assert outcome == "goal"
    ep.finish()
    m = ep.metrics()
    assert m["success"] and not m["collided"] and m["outcome"] == "goal"
    assert m["centering_rms_m"] == pytest.approx(0.1)
    assert m["sim_time_s"] == 2.0
    assert m["mean_speed_mps"] == pytest.approx(m["path_length_m"] / 2.0, abs=1e-4)


@pytest.mark.parametrize("branch", ["left", "right"])
def test_world_t_junction_is_open_both_ways_with_the_goal_in_one_branch(branch: str) -> None:
    w = build_world(WorldConfig(kind="T", width_m=3.0, segments_m=[10.0, 8.0], turn=branch))
    s = 1.0 if branch == "left" else -1.0
    assert w.wall_distance(5.0, 0.0) == pytest.approx(1.5)  # the stem: half a width
    assert w.wall_distance(10.0, 0.0) == pytest.approx(1.5)  # the junction: far wall 1.5 ahead
    for side in (1.0, -1.0):  # both branches are corridors 3 m wide, open 8 m and more
        assert w.wall_distance(10.0, side * 6.0) == pytest.approx(1.5)
    assert w.crossed_goal((10.0, s * 7.9), (10.0, s * 8.1))
    assert not w.crossed_goal((10.0, -s * 7.9), (10.0, -s * 8.1))  # the other branch
    assert w.straight_offset(5.0, 0.2) == pytest.approx(0.2)
    assert w.straight_offset(9.7, s * 5.0) == pytest.approx(0.3 * s)  # in the goal branch
    with pytest.raises(ConfigError, match="a T has 2 lengths"):
        build_world(WorldConfig(kind="T", segments_m=[10.0]))
