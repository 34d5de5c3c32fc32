"""Building templates: two walls of an L-shaped building are completed into an outline that fits them."""

from __future__ import annotations

import numpy as np

from primitives.perception.building_templates import coverage, fit_error, match_building
from primitives.perception.walls import Wall, fit_walls, merge_walls


def test_walls_from_points_and_merging() -> None:
    rng = np.random.default_rng(0)
    xs = np.linspace(0.0, 8.0, 60)
    pts = np.stack([xs, rng.normal(0.0, 0.03, 60)], axis=1)
    walls = fit_walls(pts)
    assert len(walls) == 1 and abs(walls[0].length - 8.0) < 0.3
    merged = merge_walls(walls, [Wall((8.5, 0.02), (12.0, 0.0), 20)])
    assert len(merged) == 1 and abs(merged[0].length - 12.0) < 0.3


def test_match_prefers_an_outline_through_the_walls() -> None:
    walls = [Wall((0.0, 0.0), (10.0, 0.0), 40), Wall((10.0, 0.0), (10.0, 8.0), 30)]
    fit = match_building(walls, robot_xy=(14.0, -6.0))
    assert fit is not None
    assert fit.error < 0.05
    assert fit_error(walls, fit.outline) < 0.05
    assert coverage(walls, fit.outline) > 0.4
    cx, cy = fit.centre
    assert cx < 10.0 and cy > 0.0  # the building lies away from the robot
