"""The grid map and paths: a scan makes a wall occupied and the space before it free; the planned
path goes around the wall; predicted outlines are impassable."""

from __future__ import annotations

import math

import numpy as np

from primitives.navigation.costmap import combine
from primitives.navigation.occupancy import GridFrame, OccupancyGrid
from primitives.navigation.paths import cost_field, path_length, smooth


def _wall_scan(grid: OccupancyGrid) -> None:
    """A sensor at the origin, 0.7 m up, sees a wall along x = 6, |y| ≤ 4 (rays over ±60°)."""
    origin = np.array([0.0, 0.0, 0.7])
    ends, returned = [], []
    for a in np.radians(np.linspace(-60, 60, 241)):
        d = np.array([math.cos(a), math.sin(a)])
        t = 6.0 / d[0]
        hit = abs(t * d[1]) <= 4.0
        length = t if hit else 20.0
        ends.append([*(d * length), 0.7])
        returned.append(hit)
    grid.integrate(origin, np.array(ends), np.array(returned), free_range=20.0)


def test_scan_marks_the_wall_and_the_free_space() -> None:
    grid = OccupancyGrid(GridFrame.around(0.0, 0.0, 20.0, 0.5))
    _wall_scan(grid)
    occupied = grid.occupied()
    r, c = grid.frame.cells(np.array([[6.1, 0.0], [3.0, 0.0], [9.0, 0.0]]))
    assert occupied[r[0], c[0]]
    assert grid.free()[r[1], c[1]] and not grid.seen()[r[2], c[2]]  # behind the wall: unseen
    assert grid.free_share(np.array([[3.0, 0.0], [3.0, 1.0]])) == 1.0


def test_paths_go_around_walls_and_predicted_buildings() -> None:
    frame = GridFrame.around(0.0, 0.0, 20.0, 0.5)
    grid = OccupancyGrid(frame)
    _wall_scan(grid)
    cost = combine(frame, grid.occupied(), grid.seen(), keep_free=[(0.0, 0.0)])
    field = cost_field(frame, cost, (0.0, 0.0))
    path = smooth(field.path_to((10.0, 0.0)), frame, cost)
    assert path and math.dist(path[-1], (10.0, 0.0)) < 0.5
    assert path_length(path) > 11.0  # around the wall, not through it
    assert all(max(abs(y) for _, y in path) > 3.5 for _ in [0])
    building = np.array([[8.0, -3.0], [14.0, -3.0], [14.0, 3.0], [8.0, 3.0]])
    blocked = combine(frame, grid.occupied(), grid.seen(), predicted_outlines=[building], keep_free=[(0.0, 0.0)])
    field = cost_field(frame, blocked, (0.0, 0.0))
    assert not np.isfinite(field.cost_at(np.array([[11.0, 0.0]]))[0])
