"""World-file messages that say what is wrong (issue 14): a NaN names its element,
a wrong shape its shape, an unknown key lists every key a world file may have."""

from __future__ import annotations

from pathlib import Path

import pytest
from tauframe.plugins.platforms.pybullet_sim.worlds import WorldConfig, build_world

from tauframe.errors import DataError

GOOD = "walls: [[0, 1, 10, 1], [0, -1, 10, -1]]\nstart: [0, 0, 0]\ngoal: [[9, 1], [9, -1]]\n"


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        (GOOD.replace("[0, -1, 10, -1]", "[0, .nan, 10, -1]"), r"walls.1.1: must be a finite"
         r" number \(got nan\)"),
        (GOOD.replace("[0, -1, 10, -1]", "[0, -1, 10]"), r"walls: expected Nx4 finite numbers"
         r" \(rows of one length\)"),
        (GOOD.replace("start: [0, 0, 0]", "start: [0, 0]"), r"start: expected 3 finite"
         r" numbers, got 2$"),
        (GOOD + "widht_m: 3\n", r"unknown key 'widht_m' \(expected walls, start, goal,"
         r" centreline, width_m\)"),
        (GOOD + "width_m: -2\n", r"width_m: must be > 0 \(got -2\)"),
        (GOOD + "width_m: [1, 2]\n", r"width_m: expected one finite number, got 2$"),
    ],
)  # fmt: skip
def test_world_file_problems_are_named(tmp_path: Path, text: str, expected: str) -> None:
    path = tmp_path / "w.yaml"
    path.write_text(text)
    with pytest.raises(DataError, match=expected):
        build_world(WorldConfig(file=str(path)))
