"""ROI layouts: counts, names, coverage, and bad configs as one-line errors."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from tauframe.plugins.rois.bands import Bands, BandsConfig
from tauframe.plugins.rois.explicit import Explicit, ExplicitConfig
from tauframe.plugins.rois.grid import Grid, GridConfig
from tauframe.plugins.rois.paper5 import Paper5, Paper5Config

from tauframe.config.model import validate
from tauframe.core.pipeline import Pipeline
from tauframe.core.types import Roi
from tauframe.errors import ConfigError
from tauframe.extend.registry import Registry

W, H = 640, 480


def pixel_centres(y0: float = 0.0, y1: float = 1.0) -> np.ndarray:
    xs, ys = np.meshgrid(np.arange(W) + 0.5, np.arange(round(y0 * H), round(y1 * H)) + 0.5)
    return np.stack([xs.ravel(), ys.ravel()], axis=1)


def membership(regions: list[Roi], points: np.ndarray) -> np.ndarray:
    """How many regions each point falls in."""
    counts: np.ndarray = sum(r.contains(points).astype(int) for r in regions)  # type: ignore[assignment]
    return counts


def config(registry: Registry, rois: dict[str, Any]) -> Any:
    return validate({"platform": {"type": "synthetic"}, "rois": rois}, registry, "t.yaml")


def test_rois_layouts_are_registered(registry: Registry) -> None:
    assert {"paper5", "bands", "grid", "explicit"} <= set(registry.names("rois"))


def test_rois_paper5_reference_fractions() -> None:
    regions = {r.name: r for r in Paper5(Paper5Config()).regions(1200, 1200)}
    assert list(regions) == ["fl", "l", "c", "r", "fr"]
    box = {n: (r.x0, r.y0, r.x1, r.y1) for n, r in regions.items()}
    assert box["fl"] == pytest.approx((0, 0, 300, 750))
    assert box["l"] == pytest.approx((300, 100, 500, 700))
    assert box["c"] == pytest.approx((550, 300, 650, 600))
    for left, right in (("fl", "fr"), ("l", "r")):  # mirrored about the vertical centre
        a, b = regions[left], regions[right]
        assert (a.x0, a.x1, a.y0, a.y1) == pytest.approx((1200 - b.x1, 1200 - b.x0, b.y0, b.y1))


@pytest.mark.parametrize(
    ("n", "names"),
    [
        (1, ["c"]),
        (3, ["l", "c", "r"]),
        (5, ["fl", "l", "c", "r", "fr"]),
        (4, ["b0", "b1", "b2", "b3"]),
    ],
)
def test_rois_bands_default_names(n: int, names: list[str]) -> None:
    assert [r.name for r in Bands(BandsConfig(n=n)).regions(W, H)] == names


@pytest.mark.parametrize("n", [1, 2, 7, 13])
def test_rois_bands_cover_their_rows_once(n: int) -> None:
    regions = Bands(BandsConfig(n=n, y0=0.25, y1=0.75)).regions(W, H)
    assert len(regions) == n
    np.testing.assert_array_equal(membership(regions, pixel_centres(0.25, 0.75)), 1)
    outside = pixel_centres(0.0, 0.25)
    assert membership(regions, outside).max() == 0
    widths = [r.x1 - r.x0 for r in regions]
    assert widths == pytest.approx([W / n] * n)


def test_rois_bands_custom_names() -> None:
    regions = Bands(BandsConfig(n=2, names=["left", "right"])).regions(W, H)
    assert [r.name for r in regions] == ["left", "right"]
    assert regions[0].x1 == regions[1].x0 == W / 2


@pytest.mark.parametrize(("rows", "cols"), [(1, 1), (2, 3), (4, 5)])
def test_rois_grid_names_and_coverage(rows: int, cols: int) -> None:
    regions = Grid(GridConfig(rows=rows, cols=cols)).regions(W, H)
    assert [r.name for r in regions] == [f"r{i}c{j}" for i in range(rows) for j in range(cols)]
    np.testing.assert_array_equal(membership(regions, pixel_centres()), 1)


def test_rois_grid_restricted_to_part_of_the_image() -> None:
    regions = Grid(GridConfig(rows=2, cols=2, y0=0.5)).regions(W, H)
    assert min(r.y0 for r in regions) == H / 2
    assert membership(regions, pixel_centres(0.0, 0.5)).max() == 0
    np.testing.assert_array_equal(membership(regions, pixel_centres(0.5, 1.0)), 1)


def test_rois_explicit_in_pixels_in_given_order() -> None:
    cfg = ExplicitConfig.model_validate(
        {
            "regions": [
                {"name": "ahead", "x0": 0.4, "y0": 0.2, "x1": 0.6, "y1": 0.5},
                {"name": "floor", "x0": 0.0, "y0": 0.8, "x1": 1.0, "y1": 1.0},
            ]
        }
    )
    regions = Explicit(cfg).regions(W, H)
    assert [(r.name, r.x0, r.y0, r.x1, r.y1) for r in regions] == [
        ("ahead", 256.0, 96.0, 384.0, 240.0),
        ("floor", 0.0, 384.0, 640.0, 480.0),
    ]


def rect(name: str = "a", **kw: float) -> dict[str, Any]:
    return {"name": name, "x0": 0.0, "y0": 0.0, "x1": 1.0, "y1": 1.0, **kw}


@pytest.mark.parametrize(
    ("rois", "message"),
    [
        ({"type": "explicit", "regions": []}, r"rois: regions: at least one region is needed"),
        (
            {"type": "explicit", "regions": [rect(x0=0.6, x1=0.4)]},
            r"rois\.regions\.0: x0 \(0\.6\) must be less than x1 \(0\.4\) in 'a'",
        ),
        (
            {"type": "explicit", "regions": [rect(y0=0.5, y1=0.5)]},
            r"y0 \(0\.5\) must be less than y1 \(0\.5\)",
        ),
        (
            {"type": "explicit", "regions": [rect(x1=1.5)]},
            r"rois\.regions\.0\.x1: must be less than or equal to 1",
        ),
        ({"type": "explicit", "regions": [rect(), rect()]}, r"duplicate ROI names a"),
        ({"type": "explicit", "regions": [rect(name="a b")]}, r"rois\.regions\.0\.name"),
        ({"type": "bands", "n": 3, "names": ["a", "b"]}, r"2 names for n = 3 bands"),
        ({"type": "bands", "n": 2, "names": ["a", "a"]}, r"duplicate ROI names a"),
        ({"type": "bands", "y0": 0.7, "y1": 0.2}, r"y0 \(0\.7\) must be less than y1"),
        ({"type": "bands", "n": 0}, r"rois\.n: must be greater than or equal to 1"),
        ({"type": "grid", "rows": 2, "x0": 0.5, "x1": 0.5}, r"x0 \(0\.5\) must be less than x1"),
    ],
)
def test_rois_bad_config_rejected_with_one_line(
    registry: Registry, rois: dict[str, Any], message: str
) -> None:
    with pytest.raises(ConfigError, match=message) as info:
        config(registry, rois)
    assert len(info.value.problems) == 1 and "\n" not in info.value.problems[0]
    assert info.value.problems[0].startswith("t.yaml")


def test_rois_layout_carries_the_roi_statistics(registry: Registry) -> None:
    c = config(registry, {"type": "grid", "rows": 2, "statistic": "median", "min_count": 3})
    assert (c.rois.statistic, c.rois.min_count, c.rois.rows) == ("median", 3, 2)


def test_rois_names_are_what_controllers_reference(registry: Registry) -> None:
    """Five default bands carry the paper's names, so the default balancing law runs on
    them; a grid does not, and the pipeline's cross-check names the missing ROI."""
    Pipeline.check_only(config(registry, {"type": "bands"}), registry, "t.yaml")
    with pytest.raises(ConfigError, match=r"ROI 'f[lr]' is not in the layout"):
        Pipeline.check_only(config(registry, {"type": "grid"}), registry, "t.yaml")
